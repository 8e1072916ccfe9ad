#include "media/clip_preparation.h"

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include "media/subprocess.h"

namespace scalestudy::media {
namespace {

namespace fs = std::filesystem;

const std::set<std::string>& ClipExtensions() {
  static const std::set<std::string> extensions = {".mp4", ".mov", ".m4v", ".webm",
                                                   ".mkv", ".avi", ".ogv"};
  return extensions;
}

std::string Lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

// ffmpeg's last line of complaint, for a failure message.
std::string LastLine(const std::string& err) {
  std::string text = err;
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  const size_t at = text.rfind('\n');
  return at == std::string::npos ? text : text.substr(at + 1);
}

}  // namespace

std::vector<std::string> VideoCommand(const std::string& in, const std::string& out_mp4,
                                      const PreparationOptions& options) {
  const std::string h = std::to_string(options.height);
  const std::string kbps = std::to_string(options.max_kbps);
  return {"ffmpeg", "-hide_banner", "-loglevel", "error", "-nostdin", "-y", "-i", in,
          // No taller than `height`, never upscaled, both sides even (yuv420p needs it).
          "-vf", "scale=-2:'trunc(min(" + h + ",ih)/2)*2',format=yuv420p", "-c:v", "libx264",
          "-preset", "medium", "-crf", "23", "-profile:v", "high", "-maxrate", kbps + "k",
          "-bufsize", kbps + "k", "-an", "-movflags", "+faststart", out_mp4};
}

std::vector<std::string> PosterCommand(const std::string& out_mp4, const std::string& out_jpg) {
  return {"ffmpeg", "-hide_banner", "-loglevel", "error", "-nostdin", "-y",   "-i",
          out_mp4,  "-frames:v",    "1",         "-q:v",  "3",        out_jpg};
}

namespace {

// The clips of `in_dir` to prepare, sorted; an error (naming the option) for a bad folder or
// option, two clips of one name, or none.
base::StatusOr<std::vector<fs::path>> ClipsToPrepare(const std::string& in_dir,
                                                     const std::string& out_dir,
                                                     const PreparationOptions& options) {
  std::error_code error;
  if (!fs::is_directory(in_dir, error))
    return base::Status::InvalidArgument("in", in_dir + ": no such folder");
  if (options.height < 120 || options.height % 2 != 0)
    return base::Status::InvalidArgument("height", "must be an even number of at least 120");
  if (options.max_kbps < 100)
    return base::Status::InvalidArgument("max-kbps", "must be at least 100 kbit/s");
  fs::create_directories(out_dir, error);
  if (error) return base::Status::InvalidArgument("out", out_dir + ": " + error.message());
  if (fs::equivalent(in_dir, out_dir, error))
    return base::Status::InvalidArgument(
        "out", "write the copies to another folder than the originals (" + in_dir + ")");
  std::vector<fs::path> clips;
  for (const auto& entry : fs::directory_iterator(in_dir, error))
    if (entry.is_regular_file() && ClipExtensions().count(Lower(entry.path().extension())))
      clips.push_back(entry.path());
  if (error) return base::Status::InvalidArgument("in", in_dir + ": " + error.message());
  std::sort(clips.begin(), clips.end());
  std::set<std::string> stems;
  for (const auto& clip : clips)
    if (!stems.insert(clip.stem().string()).second)
      return base::Status::InvalidArgument(
          "in", in_dir + ": two clips are named " + clip.stem().string() +
                    " (with different extensions); each trajectory needs one");
  if (clips.empty())
    return base::Status::InvalidArgument("in", in_dir + ": no clips (*.mp4, *.mov, *.webm, ...)");
  return clips;
}

// One clip's web-ready copy and poster in `out_dir`; what failed, or "". The copy is written
// under a temporary name: never a half clip under its name.
std::string PrepareClip(const fs::path& clip, const std::string& out_dir,
                        const PreparationOptions& options) {
  const std::string stem = clip.stem().string();
  const std::string mp4 = (fs::path(out_dir) / (stem + ".mp4")).string();
  const std::string jpg = (fs::path(out_dir) / (stem + ".jpg")).string();
  const std::string partial = mp4 + ".partial.mp4";
  std::string failure;
  auto video = RunProgram(VideoCommand(clip.string(), partial, options));
  if (!video.ok()) {
    failure = video.status().message() + " (apt-get install ffmpeg)";
  } else if (video->exit_code != 0) {
    failure = "ffmpeg failed: " + LastLine(video->err);
  } else {
    std::error_code renamed;
    fs::rename(partial, mp4, renamed);
    if (renamed) failure = renamed.message();
  }
  if (failure.empty()) {
    auto poster = RunProgram(PosterCommand(mp4, jpg));
    if (!poster.ok() || poster->exit_code != 0)
      failure =
          "the poster failed: " + (poster.ok() ? LastLine(poster->err) : poster.status().message());
  }
  std::error_code ignored;
  fs::remove(partial, ignored);
  return failure;
}

}  // namespace

base::StatusOr<PreparationReport> PrepareClips(const std::string& in_dir,
                                               const std::string& out_dir,
                                               const PreparationOptions& options) {
  auto listed = ClipsToPrepare(in_dir, out_dir, options);
  if (!listed.ok()) return listed.status();
  const std::vector<fs::path>& clips = *listed;
  PreparationReport report;
  std::mutex mutex;  // guards report and progress
  std::atomic<size_t> next{0};
  int done = 0;
  const int total = static_cast<int>(clips.size());
  auto work = [&] {
    for (size_t i = next++; i < clips.size(); i = next++) {
      const std::string failure = PrepareClip(clips[i], out_dir, options);
      std::lock_guard lock(mutex);
      if (failure.empty()) {
        ++report.prepared;
      } else {
        report.failures.push_back(clips[i].filename().string() + ": " + failure);
      }
      ++done;
      if (options.progress) options.progress(done, total);
    }
  };
  const int jobs = std::clamp(
      options.jobs > 0 ? options.jobs : static_cast<int>(std::thread::hardware_concurrency()), 1,
      total);
  std::vector<std::thread> pool;
  for (int t = 1; t < jobs; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  std::sort(report.failures.begin(), report.failures.end());
  return report;
}

}  // namespace scalestudy::media
