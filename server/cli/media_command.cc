#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/options.h"
#include "cli/progress_bar.h"
#include "media/clip_check.h"
#include "media/clip_preparation.h"

namespace scalestudy {
namespace {

constexpr char kMediaUsage[] =
    "scalestudy media: a study's video clips for the web\n"
    "  media check DIR                 inspect every *.mp4 of DIR as check-protocol does\n"
    "  media prepare IN_DIR OUT_DIR [--height 480|720] [--max-kbps N] [--jobs N]\n"
    "        web-ready copies of any clips ffmpeg reads: H.264, yuv420p, index first, capped\n"
    "        bitrate, no sound, and a poster (<name>.jpg) for each\n";

int Check(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir, error))
    if (entry.is_regular_file() && entry.path().extension() == ".mp4")
      files.push_back(entry.path().filename().string());
  if (error) {
    std::cerr << "scalestudy media check: " << dir << ": " << error.message() << "\n";
    return 1;
  }
  std::sort(files.begin(), files.end());
  auto inspection = media::InspectClips(dir, files, {.progress = ProgressBar("inspecting videos")});
  if (!inspection.ok()) {
    std::cerr << "scalestudy media check: " << inspection.status().message() << "\n";
    return 1;
  }
  auto findings = media::CheckClips(inspection->clips);
  findings.insert(findings.end(), inspection->unreadable.begin(), inspection->unreadable.end());
  for (const auto& line : media::DescribeFindings(dir, *inspection, findings, 1000))
    std::cout << line << "\n";
  if (findings.empty()) std::cout << media::PredictedWaitLine(dir, *inspection) << "\n";
  std::cout << dir << ": " << files.size() << " clips, "
            << (findings.empty() ? "web-ready" : std::to_string(findings.size()) + " problems")
            << "\n";
  return findings.empty() ? 0 : 1;
}

// `media prepare IN_DIR OUT_DIR [options]` (args after "prepare"): the folders and the options
// into `in_out` and `prepare`; an exit code when the command stops here.
std::optional<int> ReadPrepareOptions(const std::vector<std::string>& args,
                                      std::vector<std::string>& in_out,
                                      media::PreparationOptions& prepare) {
  namespace po = boost::program_options;
  po::options_description options("media prepare options");
  options.add_options()("help,h", "show this help")(
      "height", po::value(&prepare.height)->default_value(720),
      "the copies' height at most, in pixels (480 or 720; a smaller clip keeps its own)")(
      "max-kbps", po::value(&prepare.max_kbps)->default_value(1000),
      "the copies' bitrate cap in kbit/s (measured on a 1.6 Mbit/s link: a 720p pair at about "
      "1080 kbit/s played after a median 1.5 s, at 440 kbit/s after 0.8 s)")(
      "jobs", po::value(&prepare.jobs)->default_value(0),
      "clips encoded at once (0: one per core)");
  std::vector<std::string> rest;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i].rfind("-", 0) == 0) {
      rest.push_back(args[i]);
      if (args[i] != "--help" && args[i] != "-h" && args[i].find('=') == std::string::npos &&
          i + 1 < args.size())
        rest.push_back(args[++i]);
    } else {
      in_out.push_back(args[i]);
    }
  }
  po::variables_map vm;
  if (auto exit_code = ParseOptions(rest, options, vm, "scalestudy media prepare", kMediaUsage))
    return exit_code;
  if (in_out.size() != 2)
    return CommandError("media", "prepare takes IN_DIR and OUT_DIR", 2, kMediaUsage);
  return std::nullopt;
}

int Prepare(const std::string& in_dir, const std::string& out_dir,
            media::PreparationOptions prepare) {
  prepare.progress = ProgressBar("preparing");
  const auto started = std::chrono::steady_clock::now();
  auto report = media::PrepareClips(in_dir, out_dir, prepare);
  if (!report.ok()) {
    std::cerr << "scalestudy media prepare: --" << report.status().field() << ": "
              << report.status().message() << "\n";
    return 2;
  }
  for (const auto& failure : report->failures)
    std::cerr << "scalestudy media prepare: " << failure << "\n";
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::cout << "prepared " << report->prepared << " clips into " << out_dir << " in "
            << static_cast<int>(seconds + 0.5) << " s"
            << (report->failures.empty()
                    ? ""
                    : "; " + std::to_string(report->failures.size()) + " failed")
            << "\n";
  return report->failures.empty() ? 0 : 1;
}

}  // namespace

int MediaCommand(const std::vector<std::string>& args) {
  if (args.empty()) return CommandError("media", "which action, check or prepare?", 2, kMediaUsage);
  if (args[0] == "--help" || args[0] == "-h") {
    std::cout << kMediaUsage;
    return 0;
  }
  const std::string action = args[0];
  if (action == "check") {
    if (args.size() != 2) return CommandError("media", "check takes one folder", 2, kMediaUsage);
    return Check(args[1]);
  }
  if (action != "prepare")
    return CommandError("media", "unknown action '" + action + "'", 2, kMediaUsage);
  std::vector<std::string> in_out;
  media::PreparationOptions prepare;
  if (auto exit_code = ReadPrepareOptions({args.begin() + 1, args.end()}, in_out, prepare))
    return *exit_code;
  return Prepare(in_out[0], in_out[1], prepare);
}

}  // namespace scalestudy
