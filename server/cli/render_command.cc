#include <atomic>
#include <boost/program_options.hpp>
#include <chrono>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "cli/commands.h"
#include "cli/options.h"
#include "environments/renderers.h"
#include "environments/set_files.h"
#include "environments/video_writer.h"

namespace scalestudy {
namespace {

namespace fs = std::filesystem;

// A video is up to date when it and its poster exist and are newer than the set's input file.
bool UpToDate(const fs::path& mp4, const fs::path& poster, const fs::path& input) {
  std::error_code e1, e2, e3;
  const auto video_time = fs::last_write_time(mp4, e1);
  const auto poster_time = fs::last_write_time(poster, e2);
  const auto input_time = fs::last_write_time(input, e3);
  return !e1 && !e2 && !e3 && video_time >= input_time && poster_time >= input_time &&
         fs::file_size(mp4, e1) > 0;
}

// One render job per trajectory of a set, and the file whose age decides what is up to date.
struct RenderJobs {
  std::vector<std::string> ids;
  fs::path input;
  std::function<base::Status(size_t, const std::string&, const std::string&)> render;
};

base::StatusOr<RenderJobs> LoadRenderJobs(const std::string& dir, const std::string& environment) {
  if (environment == "driver") {
    auto read = environments::ReadDriverRollouts(dir);
    if (!read.ok()) return read.status();
    auto set = std::make_shared<environments::DriverRollouts>(std::move(read).value());
    return RenderJobs{set->ids, fs::path(dir) / "states.csv",
                      [set](size_t i, const std::string& mp4, const std::string& poster) {
                        return environments::RenderDriverVideo(set->rollouts[i], mp4, poster);
                      }};
  }
  auto read = environments::ReadFetchTrajectories(dir);
  if (!read.ok()) return read.status();
  auto set = std::make_shared<environments::FetchTrajectories>(std::move(read).value());
  return RenderJobs{set->ids, fs::path(dir) / "factors.csv",
                    [set](size_t i, const std::string& mp4, const std::string& poster) {
                      return environments::RenderFetchVideo(set->trajectories[i], mp4, poster);
                    }};
}

// What `scalestudy render` runs, read from its command line.
struct RenderOptions {
  std::string dir;  // --set
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool force = false;  // --force: the up-to-date videos too
};

std::optional<int> ReadRenderOptions(const std::vector<std::string>& args, RenderOptions& out) {
  namespace po = boost::program_options;
  po::options_description options(
      "scalestudy render: one MP4 (H.264) and one JPEG poster per trajectory, into SET/videos/");
  options.add_options()("help,h", "show this help")("set", po::value(&out.dir), "the set's folder")(
      "threads", po::value(&out.threads), "videos rendered in parallel")(
      "force", po::bool_switch(&out.force), "render even the videos that are up to date");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy render")) return exit_code;
  if (out.dir.empty()) {
    std::cerr << "scalestudy render: --set DIR is required\n";
    return 2;
  }
  return std::nullopt;
}

// Renders the trajectories `todo` of `jobs` into `videos` on `threads` threads, each under a
// temporary name renamed when done (an interrupted run leaves no half video), with a line of
// progress each tenth (a first render of a set takes minutes; it must not look stuck). How many
// were rendered, or the first failure.
base::StatusOr<int> RenderAll(const RenderJobs& jobs, const std::vector<size_t>& todo,
                              const fs::path& videos, int threads,
                              const std::function<double()>& seconds) {
  const size_t report_every = std::max<size_t>(1, todo.size() / 10);
  std::atomic<size_t> next{0};
  std::atomic<int> rendered{0};
  std::mutex mutex;  // the first error; also orders the progress lines
  base::Status first_error;
  auto render_one = [&](size_t i) {
    const std::string& id = jobs.ids[i];
    const fs::path tmp_mp4 = videos / (id + ".tmp.mp4"), tmp_poster = videos / (id + ".tmp.jpg");
    base::Status s = jobs.render(i, tmp_mp4.string(), tmp_poster.string());
    if (!s.ok()) return s;
    std::error_code e;
    fs::rename(tmp_poster, videos / (id + ".jpg"), e);
    if (!e) fs::rename(tmp_mp4, videos / (id + ".mp4"), e);
    return e ? base::Status::Error((videos / (id + ".mp4")).string() + ": " + e.message())
             : base::Status::Ok();
  };
  auto worker = [&] {
    for (size_t k = next++; k < todo.size(); k = next++) {
      if (base::Status s = render_one(todo[k]); !s.ok()) {
        std::lock_guard lock(mutex);
        if (first_error.ok()) first_error = s;
        continue;
      }
      const int done = ++rendered;
      if (done % report_every == 0 || done == static_cast<int>(todo.size())) {
        std::lock_guard lock(mutex);
        std::cerr << "  " << done << " / " << todo.size() << " videos (" << std::fixed
                  << std::setprecision(0) << seconds() << " s)\n"
                  << std::defaultfloat;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (!first_error.ok()) return first_error;
  return rendered.load();
}

int RunRender(const RenderOptions& options) {
  if (auto s = environments::CheckFfmpeg(); !s.ok()) return CommandError("render", s.message());
  auto environment = environments::ReadEnvironmentName(options.dir);
  if (!environment.ok()) return CommandError("render", environment.status().message());
  auto jobs = LoadRenderJobs(options.dir, *environment);
  if (!jobs.ok()) return CommandError("render", jobs.status().message());
  const fs::path videos = fs::path(options.dir) / "videos";
  std::error_code error;
  fs::create_directories(videos, error);
  if (error)
    return CommandError("render", "cannot create \"" + videos.string() + "\": " + error.message());
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::vector<size_t> todo;
  int skipped = 0;
  for (size_t i = 0; i < jobs->ids.size(); ++i) {
    const std::string& id = jobs->ids[i];
    if (!options.force && UpToDate(videos / (id + ".mp4"), videos / (id + ".jpg"), jobs->input)) {
      ++skipped;
    } else {
      todo.push_back(i);
    }
  }
  if (!todo.empty())
    std::cerr << "rendering " << todo.size() << " videos on " << options.threads << " threads ("
              << skipped << " up to date)\n";
  auto rendered = RenderAll(*jobs, todo, videos, options.threads, seconds);
  if (!rendered.ok()) return CommandError("render", rendered.status().message());
  std::cerr << "rendered " << *rendered << " videos, " << skipped << " up to date, into "
            << videos.string() << " in " << std::fixed << std::setprecision(1) << seconds()
            << " s\n";
  return 0;
}

}  // namespace

int RenderCommand(const std::vector<std::string>& args) {
  RenderOptions options;
  if (auto exit_code = ReadRenderOptions(args, options)) return *exit_code;
  return RunRender(options);
}

}  // namespace scalestudy
