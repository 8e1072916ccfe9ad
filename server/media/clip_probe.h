// What a video clip is, as a browser will meet it: its codec, pixel format, frame size, length,
// bitrate and whether the MP4 index ("moov") comes before the data, read with ffprobe (from
// Debian's ffmpeg package) and the file's own top-level boxes.
#ifndef SERVER_MEDIA_CLIP_PROBE_H_
#define SERVER_MEDIA_CLIP_PROBE_H_

#include <cstdint>
#include <optional>
#include <string>

#include "base/status.h"

namespace scalestudy::media {

struct ClipInfo {
  std::string codec;         // ffprobe's codec_name of the first video stream: "h264", "hevc", ...
  std::string pixel_format;  // "yuv420p", "yuv444p", ...
  int width = 0, height = 0;
  double seconds = 0;  // the container's duration
  double kbps = 0;     // the whole file's bitrate, kbit/s
  std::int64_t bytes = 0;
  // MP4 only (nullopt for another container): whether "moov" precedes "mdat" (ffmpeg's
  // -movflags +faststart), so that playback can start from the file's first bytes.
  std::optional<bool> index_first;
  std::int64_t index_bytes = 0;  // the moov box's size (0 when unknown)
};

// Probes the clip at `path`. Errors name the file: not readable, ffprobe missing (how to install
// it), or no video stream in it.
base::StatusOr<ClipInfo> ProbeClip(const std::string& path);

// The MP4 top-level box order of the file at `path`: whether "moov" comes before "mdat", and
// moov's size; nullopt when the file is not an MP4 (no "ftyp" first) or has neither box.
struct IndexPlacement {
  bool index_first = false;
  std::int64_t index_bytes = 0;
};
std::optional<IndexPlacement> ReadIndexPlacement(const std::string& path);

}  // namespace scalestudy::media

#endif  // SERVER_MEDIA_CLIP_PROBE_H_
