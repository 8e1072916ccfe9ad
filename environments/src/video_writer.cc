#include "environments/video_writer.h"

#include <sys/wait.h>

#include <cstdlib>

namespace scalestudy::environments {
namespace {

std::string Quote(const std::string& s) {
  std::string quoted = "'";
  for (char c : s) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// ffmpeg reading raw RGB frames of width x height at kFps from its standard input.
std::string RawInput(int width, int height) {
  return "ffmpeg -hide_banner -loglevel error -y -f rawvideo -pix_fmt rgb24 -s " +
         std::to_string(width) + "x" + std::to_string(height) + " -r " +
         std::to_string(VideoWriter::kFps) + " -i -";
}

}  // namespace

base::Status CheckFfmpeg() {
  if (std::system("ffmpeg -version >/dev/null 2>&1") == 0) return base::Status::Ok();
  return base::Status::Error(
      "ffmpeg is not installed; install it with 'apt-get install ffmpeg' (or run scripts/setup)");
}

base::StatusOr<std::unique_ptr<VideoWriter>> VideoWriter::Open(const std::string& mp4_path,
                                                               const std::string& poster_path,
                                                               int width, int height) {
  if (width % 2 != 0 || height % 2 != 0) return base::Status::Error("frame size must be even");
  const std::string command = RawInput(width, height) +
                              " -an -c:v libx264 -preset veryfast -crf 26 -pix_fmt yuv420p "
                              "-profile:v high -movflags +faststart " +
                              Quote(mp4_path);
  std::FILE* pipe = popen(command.c_str(), "w");
  if (pipe == nullptr) return base::Status::Error("cannot start ffmpeg for " + mp4_path);
  return std::unique_ptr<VideoWriter>(new VideoWriter(pipe, mp4_path, poster_path, width, height));
}

base::Status VideoWriter::WritePoster(const Canvas& frame) const {
  const std::string command =
      RawInput(width_, height_) + " -frames:v 1 -q:v 4 " + Quote(poster_path_);
  std::FILE* pipe = popen(command.c_str(), "w");
  if (pipe == nullptr) return base::Status::Error("cannot start ffmpeg for " + poster_path_);
  const auto& pixels = frame.pixels();
  const bool written = std::fwrite(pixels.data(), 1, pixels.size(), pipe) == pixels.size();
  const int status = pclose(pipe);
  if (!written || status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return base::Status::Error(poster_path_ + ": ffmpeg failed (exit status " +
                               std::to_string(status) + ")");
  return base::Status::Ok();
}

VideoWriter::~VideoWriter() {
  if (pipe_ != nullptr) pclose(pipe_);
}

base::Status VideoWriter::AddFrame(const Canvas& frame) {
  if (!poster_written_) {
    if (base::Status s = WritePoster(frame); !s.ok()) return s;
    poster_written_ = true;
  }
  const auto& pixels = frame.pixels();
  if (std::fwrite(pixels.data(), 1, pixels.size(), pipe_) != pixels.size()) {
    return base::Status::Error(path_ + ": ffmpeg stopped accepting frames");
  }
  return base::Status::Ok();
}

base::Status VideoWriter::Close() {
  const int status = pclose(pipe_);
  pipe_ = nullptr;
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    return base::Status::Error(path_ + ": ffmpeg failed (exit status " + std::to_string(status) +
                               ")");
  }
  return base::Status::Ok();
}

}  // namespace scalestudy::environments
