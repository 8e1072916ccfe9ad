// Encodes frames to an MP4 (H.264, yuv420p, +faststart: plays in Chromium, Firefox and Safari)
// and a JPEG poster of the first frame, by piping raw RGB frames to ffmpeg.
#ifndef ENVIRONMENTS_VIDEO_WRITER_H_
#define ENVIRONMENTS_VIDEO_WRITER_H_

#include <cstdio>
#include <memory>
#include <string>

#include "base/status.h"
#include "environments/canvas.h"

namespace environments {

// OK if an ffmpeg executable answers; otherwise an error that says how to install it.
base::Status CheckFfmpeg();

class VideoWriter {
 public:
  static constexpr int kFps = 30;

  // Starts ffmpeg writing `mp4_path` and `poster_path` for frames of width x height (even).
  static base::StatusOr<std::unique_ptr<VideoWriter>> Open(const std::string& mp4_path,
                                                           const std::string& poster_path,
                                                           int width, int height);
  ~VideoWriter();

  base::Status AddFrame(const Canvas& frame);
  // Flushes and waits for ffmpeg; an error if it failed.
  base::Status Close();

 private:
  explicit VideoWriter(std::FILE* pipe, std::string path) : pipe_(pipe), path_(std::move(path)) {}
  std::FILE* pipe_;
  std::string path_;
};

}  // namespace environments

#endif  // ENVIRONMENTS_VIDEO_WRITER_H_
