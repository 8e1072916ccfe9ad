// `scalestudy simulate --protocol FILE`: predicts a study's outcome from its protocol
// (protocol_simulation.h): JSON and an HTML report in --out, a table on stdout.
#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <type_traits>

#include "cli/commands.h"
#include "cli/options.h"
#include "cli/output_file.h"
#include "cli/preregistration.h"
#include "cli/protocol_simulation.h"
#include "cli/protocol_simulation_report.h"
#include "learner/trajectory_set.h"
#include "study/study_files.h"
#include "study/token.h"

namespace scalestudy {
namespace {

namespace po = boost::program_options;
using nlohmann::json;

// What `scalestudy simulate --protocol` runs, read from its command line.
struct SimulateProtocolOptions {
  std::string protocol_path;  // --protocol
  std::string out_dir;        // --out: simulation.json, report.html, preregistration.*; "": none
  bool quiet = false;         // --quiet: no progress bar
  std::string call;           // the command line, as the preregistration quotes it
  ProtocolSimulationSpec spec;
};

// Comma-separated numbers into `out`; false for anything else, and for whole numbers (ints) a
// fraction is refused, not cut. Empty items are skipped.
template <typename Number>
bool ReadNumberList(const std::string& text, std::vector<Number>& out) {
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (...) {
      return false;
    }
    if (used != item.size()) return false;
    if (std::is_integral_v<Number> &&
        (value != std::floor(value) || std::fabs(value) > std::numeric_limits<Number>::max()))
      return false;
    out.push_back(static_cast<Number>(value));
  }
  return true;
}

// Reads `args` into `out`; an exit code when the command should stop now (0 after --help, 2 after
// a usage error, printed with the option's name).
std::optional<int> ReadSimulateProtocolOptions(const std::vector<std::string>& args,
                                               SimulateProtocolOptions& out) {
  ProtocolSimulationSpec& spec = out.spec;
  std::string alphas, search;
  po::options_description options(
      "scalestudy simulate --protocol FILE: the protocol played by simulated participants");
  options.add_options()("help,h", "show this help")(
      "protocol", po::value(&out.protocol_path)->required(), "the study protocol")(
      "participants", po::value(&spec.participants)->default_value(18),
      "planned study size N: the total over all between-subject conditions")(
      "replications", po::value(&spec.replications)->default_value(20),
      "simulated studies per size")("seed", po::value(&spec.seed)->default_value(1), "random seed")(
      "threads", po::value(&spec.threads)->default_value(2),
      "simulated studies run at once (the result does not depend on it)")(
      "true-sigma", po::value(&spec.true_sigma)->default_value(0.35, "0.35"),
      "the simulated users' answer noise (the protocol's sigma is the learner's)")(
      "alphas", po::value(&alphas)->default_value("0.25,0.5,0.75,1"),
      "alpha* of participant i: the (i mod k)-th of these")(
      "search-n", po::value(&search),
      "other study sizes, comma-separated, to find the smallest N with 80% power")(
      "out", po::value(&out.out_dir),
      "write simulation.json, report.html and preregistration.md / .html here")(
      "quiet,q", po::bool_switch(&out.quiet), "no progress bar");
  // --help wherever it is, even right after --protocol (where it would be taken for the file).
  if (std::find(args.begin(), args.end(), "--help") != args.end() ||
      std::find(args.begin(), args.end(), "-h") != args.end()) {
    std::cout << options << "\n";
    return 0;
  }
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy simulate")) return exit_code;
  spec.alphas.clear();
  if (!ReadNumberList(alphas, spec.alphas))
    return CommandError("simulate", "--alphas: expected numbers, got '" + alphas + "'", 2);
  if (!ReadNumberList(search, spec.search_sizes))
    return CommandError("simulate", "--search-n: expected whole numbers, got '" + search + "'", 2);
  if (base::Status s = spec.Validate(); !s.ok()) return CommandError("simulate", s.message(), 2);
  out.call = "scalestudy simulate";
  for (const std::string& arg : args) out.call += " " + arg;
  return std::nullopt;
}

// Ctrl-C or a kill: the replications' databases (in /dev/shm, memory, until reboot) are removed
// before the process ends. Blocks the signals in the calling thread before any other thread
// exists, so only the waiting thread started here receives them.
void RemoveScratchOnStopSignals() {
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&stop_signals, signal);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::thread([stop_signals] {
    int signal = 0;
    sigwait(&stop_signals, &signal);
    RemoveProtocolSimulationScratch();
    std::cerr << "\nscalestudy simulate: stopped by " << strsignal(signal)
              << "; its temporary databases are removed\n";
    std::_Exit(128 + signal);
  }).detach();
}

// The progress bar on stderr, when it is a terminal and not --quiet; safe from every thread.
std::function<void(int, int)> SimulationProgress(bool quiet) {
  if (quiet || !isatty(STDERR_FILENO)) return [](int, int) {};
  auto mutex = std::make_shared<std::mutex>();
  return [mutex](int done, int total) {
    std::lock_guard lock(*mutex);
    const int width = 40, filled = width * done / total;
    std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, ' ') << "] "
              << done << "/" << total << " simulated studies" << std::flush;
    if (done == total) std::cerr << "\n";
  };
}

// simulation.json (the configuration and the results), report.html and the preregistration in
// --out; false after a failed write (reported).
bool WriteSimulationFiles(const SimulateProtocolOptions& options, const study::Protocol& protocol,
                          const ProtocolSimulationResult& result) {
  const ProtocolSimulationSpec& spec = options.spec;
  const json doc = {{"config",
                     {{"protocol", options.protocol_path},
                      {"participants", spec.participants},
                      {"replications", spec.replications},
                      {"seed", spec.seed},
                      {"true_sigma", spec.true_sigma},
                      {"alphas", spec.alphas},
                      {"search_n", spec.search_sizes}}},
                    {"results", ProtocolSimulationJson(result)}};
  const std::string command = "scalestudy simulate";
  const std::string& dir = options.out_dir;
  const PreregistrationText preregistration =
      WritePreregistration(protocol, spec, result, options.call);
  auto write = [&](const std::string& name, const std::string& text) {
    return WriteOutputFile(command, dir + "/" + name, [&](std::ostream& out) { out << text; });
  };
  const bool ok = write("simulation.json", doc.dump(2) + "\n") &&
                  write("report.html", ProtocolSimulationReportHtml(protocol, spec, result)) &&
                  write("preregistration.md", preregistration.markdown) &&
                  write("preregistration.html", preregistration.html);
  if (ok)
    std::cerr << "wrote " << dir << "/preregistration.md and .html (protocol SHA-256 "
              << study::Sha256Hex(protocol.source_text).substr(0, 12) << "...)\n";
  return ok;
}

int RunSimulateProtocol(const SimulateProtocolOptions& options) {
  auto protocol = study::LoadProtocol(options.protocol_path);
  if (!protocol.ok()) return CommandError("simulate", protocol.status().message(), 2);
  auto set = study::LoadTrajectories(*protocol);
  if (!set.ok())
    return CommandError("simulate", options.protocol_path + ": " + set.status().message(), 2);
  // --out is made before the simulation, so a bad one costs nothing.
  if (!options.out_dir.empty()) {
    std::error_code error;
    std::filesystem::create_directories(options.out_dir, error);
    if (error)
      return CommandError("simulate", "--out " + options.out_dir + ": " + error.message(), 2);
  }
  RemoveScratchOnStopSignals();
  auto result = SimulateProtocol(*protocol, *set, options.spec, SimulationProgress(options.quiet));
  if (!result.ok()) {
    std::cerr << "scalestudy simulate: " << result.status().message() << "\n";
    return 1;
  }
  std::cout << ProtocolSimulationSummary(*result);
  if (options.out_dir.empty()) return 0;
  return WriteSimulationFiles(options, *protocol, *result) ? 0 : 1;
}

}  // namespace

int SimulateProtocolCommand(const std::vector<std::string>& args) {
  SimulateProtocolOptions options;
  if (auto exit_code = ReadSimulateProtocolOptions(args, options)) return *exit_code;
  return RunSimulateProtocol(options);
}

}  // namespace scalestudy
