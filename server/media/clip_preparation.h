// Web-ready copies of a lab's own clips (`scalestudy media prepare`): whatever ffmpeg reads
// becomes H.264, yuv420p, index first (+faststart), no taller than the chosen height, its bitrate
// capped, without sound, with a JPEG poster of its first frame: what CheckClips asks for.
#ifndef SERVER_MEDIA_CLIP_PREPARATION_H_
#define SERVER_MEDIA_CLIP_PREPARATION_H_

#include <functional>
#include <string>
#include <vector>

#include "base/status.h"

namespace scalestudy::media {

struct PreparationOptions {
  int height = 720;  // at most (a smaller source keeps its height); an even number
  // The encoder's cap (VBV: maxrate with a one-second buffer, so the start is not front-loaded).
  // 1000 kbit/s: a 720p pair played after a median 1.5 s on a 1.6 Mbit/s link (bench/slow_link;
  // docs/operations.md, section 1).
  int max_kbps = 1000;
  int jobs = 0;  // clips encoded at once (0: one per core)
  std::function<void(int done, int total)> progress = nullptr;
};

// The ffmpeg command lines for one clip: its video (`out_mp4`) and its poster (`out_jpg`).
std::vector<std::string> VideoCommand(const std::string& in, const std::string& out_mp4,
                                      const PreparationOptions& options);
std::vector<std::string> PosterCommand(const std::string& out_mp4, const std::string& out_jpg);

// The clips of `in_dir` (*.mp4, *.mov, *.m4v, *.webm, *.mkv, *.avi, *.ogv, by name), each
// written to `out_dir` as <name>.mp4 and <name>.jpg (created if missing; never `in_dir`).
// Errors name the clip and carry ffmpeg's own message; the clips done stay done.
struct PreparationReport {
  int prepared = 0;
  std::vector<std::string> failures;  // "<file>: <why>"
};
base::StatusOr<PreparationReport> PrepareClips(const std::string& in_dir,
                                               const std::string& out_dir,
                                               const PreparationOptions& options);

}  // namespace scalestudy::media

#endif  // SERVER_MEDIA_CLIP_PREPARATION_H_
