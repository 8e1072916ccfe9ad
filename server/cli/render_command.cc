#include <atomic>
#include <boost/program_options.hpp>
#include <chrono>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <mutex>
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

}  // namespace

int RenderCommand(const std::vector<std::string>& args) {
  namespace po = boost::program_options;
  std::string dir;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool force = false;
  po::options_description options(
      "scalestudy render: one MP4 (H.264) and one JPEG poster per trajectory, into SET/videos/");
  options.add_options()("help,h", "show this help")("set", po::value(&dir), "the set's folder")(
      "threads", po::value(&threads), "videos rendered in parallel")(
      "force", po::bool_switch(&force), "render even the videos that are up to date");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy render")) return *exit_code;
  if (dir.empty()) {
    std::cerr << "scalestudy render: --set DIR is required\n";
    return 2;
  }
  if (auto s = environments::CheckFfmpeg(); !s.ok()) {
    std::cerr << "scalestudy render: " << s.message() << "\n";
    return 1;
  }
  auto environment = environments::ReadEnvironmentName(dir);
  if (!environment.ok()) {
    std::cerr << "scalestudy render: " << environment.status().message() << "\n";
    return 1;
  }
  auto jobs = LoadRenderJobs(dir, *environment);
  if (!jobs.ok()) {
    std::cerr << "scalestudy render: " << jobs.status().message() << "\n";
    return 1;
  }
  const std::vector<std::string>& ids = jobs->ids;
  const fs::path& input = jobs->input;
  const auto& render = jobs->render;
  const fs::path videos = fs::path(dir) / "videos";
  std::error_code error;
  fs::create_directories(videos, error);
  if (error) {
    std::cerr << "scalestudy render: cannot create " << videos << ": " << error.message() << "\n";
    return 1;
  }
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  // What is to be rendered, and a line of progress each tenth of it (a first render of a set
  // takes minutes; it must not look stuck).
  std::vector<size_t> todo;
  int skipped = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (!force && UpToDate(videos / (ids[i] + ".mp4"), videos / (ids[i] + ".jpg"), input)) {
      ++skipped;
    } else {
      todo.push_back(i);
    }
  }
  if (!todo.empty())
    std::cerr << "rendering " << todo.size() << " videos on " << threads << " threads (" << skipped
              << " up to date)\n";
  const size_t report_every = std::max<size_t>(1, todo.size() / 10);
  std::atomic<size_t> next{0};
  std::atomic<int> rendered{0};
  std::mutex error_mutex;  // also orders the progress lines
  std::string first_error;
  auto worker = [&] {
    for (size_t k = next++; k < todo.size(); k = next++) {
      const size_t i = todo[k];
      const fs::path mp4 = videos / (ids[i] + ".mp4");
      const fs::path poster = videos / (ids[i] + ".jpg");
      // Write under temporary names and rename, so an interrupted run leaves no half video.
      const fs::path tmp_mp4 = videos / (ids[i] + ".tmp.mp4");
      const fs::path tmp_poster = videos / (ids[i] + ".tmp.jpg");
      base::Status s = render(i, tmp_mp4.string(), tmp_poster.string());
      if (s.ok()) {
        std::error_code e;
        fs::rename(tmp_poster, poster, e);
        if (!e) fs::rename(tmp_mp4, mp4, e);
        if (e) s = base::Status::Error(mp4.string() + ": " + e.message());
      }
      if (!s.ok()) {
        std::lock_guard lock(error_mutex);
        if (first_error.empty()) first_error = s.message();
        continue;
      }
      const int done = ++rendered;
      if (done % report_every == 0 || done == static_cast<int>(todo.size())) {
        std::lock_guard lock(error_mutex);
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
  if (!first_error.empty()) {
    std::cerr << "scalestudy render: " << first_error << "\n";
    return 1;
  }
  std::cerr << "rendered " << rendered << " videos, " << skipped << " up to date, into "
            << videos.string() << " in " << std::fixed << std::setprecision(1) << seconds()
            << " s\n";
  return 0;
}

}  // namespace scalestudy
