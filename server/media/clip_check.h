// Whether a study's clips are ready for the web: each clip against what every browser plays
// (H.264, yuv420p, the MP4 index first, a bitrate a slow link carries) and against the rest of
// its set (a pair is played side by side and synced: equal lengths and frame sizes), with the
// predicted wait before a pair plays on a slow link. Findings name the file and what to do.
#ifndef SERVER_MEDIA_CLIP_CHECK_H_
#define SERVER_MEDIA_CLIP_CHECK_H_

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "base/status.h"
#include "media/clip_probe.h"

namespace scalestudy::media {

// The slow link the predictions assume (a weak mobile connection, as Chromium's "Slow 4G"-like
// emulation in the browser tests): 1.6 Mbit/s down, 150 ms round trip.
inline constexpr double kSlowLinkKbps = 1600;
inline constexpr double kSlowLinkRoundTripSeconds = 0.15;
// How much of a clip the prediction assumes a browser loads before it can play: fitted to
// Chromium's `canplay` on an emulated 1.6 Mbit/s link (bench/slow_link: 720p pairs at 435, 756
// and 1076 kbit/s waited a median 0.81, 1.11 and 1.46 s, two round trips plus 0.85 s of each
// clip; at `canplay` the page had 0.6 to 1.5 s of each buffered).
inline constexpr double kStartBufferSeconds = 0.85;
// Beyond these a clip is flagged: more than a side-by-side video needs (above 1500 kbit/s a
// pair's predicted wait on the slow link passes 1.9 s).
inline constexpr int kMaxWebHeight = 720;
inline constexpr double kMaxWebKbps = 1500;
// A pair's clips may differ in length by this much before the synced pair visibly ends apart.
inline constexpr double kDurationToleranceSeconds = 0.25;

struct NamedClip {
  std::string file;  // as shown in findings (the file name)
  ClipInfo clip;
};

struct ClipFinding {
  std::string file;
  std::string kind;     // "codec", "pixel_format", "container", "index", "height", "bitrate",
                        // "duration", "frame_size" or "unreadable"
  std::string problem;  // what is wrong and why it matters
};

// Every finding, file by file in the order given; a clip may have several.
std::vector<ClipFinding> CheckClips(const std::vector<NamedClip>& clips);

// Seconds from a pair's display until both clips can play over the slow link (both loading at
// once): two round trips (the request, and the range request once the index is read; one more
// for a clip whose index is at its end) plus each clip's index and first kStartBufferSeconds of
// data at kSlowLinkKbps. Fitted to web-ready clips: for an index at the end Chromium loads more
// (1080p clips at 10 Mbit/s waited 17.6 s where this says 11.4 s), a lower bound there.
double PredictedPairWaitSeconds(const ClipInfo& a, const ClipInfo& b);

// Probes every file of `files` in `dir` (names, not paths), in parallel, reusing what an earlier
// run stored in `dir`/.scalestudy-media.json for a file of the same size and time (written back
// when the folder is writable). A file ffprobe cannot read is a finding, not an error; an error
// only when ffprobe cannot run at all. `progress(done, total)` is called as each clip that had
// to be probed (`total` of them; none when the cache had every one) is done.
struct InspectionOptions {
  int threads = 0;  // 0: one per core
  std::function<void(int done, int total)> progress = nullptr;
};
struct Inspection {
  std::vector<NamedClip> clips;         // those read, in the order of `files`
  std::vector<ClipFinding> unreadable;  // those not
  int probed = 0;                       // not from the cache
};
base::StatusOr<Inspection> InspectClips(const std::string& dir,
                                        const std::vector<std::string>& files,
                                        const InspectionOptions& options = {});

// "DIR: predicted wait before a pair plays at 1.6 Mbit/s: median 0.9 s, slowest 1.4 s", over
// every pair of the inspected clips.
std::string PredictedWaitLine(const std::string& dir, const Inspection& inspection);

// The lines check-protocol and serve print for `findings` of the clips in `dir`: one per file
// and problem (at most `per_problem` files per kind of problem, then how many more), then the
// predicted waits and how to fix each kind. None when there are no findings.
std::vector<std::string> DescribeFindings(const std::string& dir, const Inspection& inspection,
                                          const std::vector<ClipFinding>& findings,
                                          size_t per_problem = 5);

}  // namespace scalestudy::media

#endif  // SERVER_MEDIA_CLIP_CHECK_H_
