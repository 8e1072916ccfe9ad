// Encodes frames to an MP4 (H.264, yuv420p, +faststart: plays in Chromium, Firefox and Safari)
// and a JPEG poster of the first frame, by piping raw RGB frames to ffmpeg.
#ifndef ENVIRONMENTS_VIDEO_WRITER_H_
#define ENVIRONMENTS_VIDEO_WRITER_H_

#include <cstdio>
#include <memory>
#include <string>

#include "base/status.h"
#include "environments/canvas.h"

namespace scalestudy::environments {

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

  // The first frame is also the poster (encoded by a short ffmpeg run of its own: a second
  // output of the video's ffmpeg would cost a third of its time).
  base::Status AddFrame(const Canvas& frame);
  // Flushes and waits for ffmpeg; an error if it failed.
  base::Status Close();

 private:
  VideoWriter(std::FILE* pipe, std::string path, std::string poster_path, int width, int height)
      : pipe_(pipe),
        path_(std::move(path)),
        poster_path_(std::move(poster_path)),
        width_(width),
        height_(height) {}
  base::Status WritePoster(const Canvas& frame) const;

  std::FILE* pipe_;
  std::string path_, poster_path_;
  int width_, height_;
  bool poster_written_ = false;
};

}  // namespace scalestudy::environments

#endif  // ENVIRONMENTS_VIDEO_WRITER_H_
