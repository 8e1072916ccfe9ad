#include <boost/program_options.hpp>
#include <chrono>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/options.h"
#include "environments/driver_set.h"
#include "environments/fetch.h"
#include "environments/set_files.h"

namespace scalestudy {
namespace {

constexpr char kEnvsUsage[] =
    "usage: scalestudy envs generate driver [--variant extended|original] [--n 200] [--seed S] "
    "--out DIR\n"
    "       scalestudy envs generate fetch [--n 120] [--seed S] --out DIR\n";

// What `scalestudy envs generate ENVIRONMENT` runs, read from its command line.
struct EnvsOptions {
  std::string environment;  // driver or fetch (checked when run)
  std::string variant = "extended";
  std::string out;
  int n = 0;  // default: 120 for fetch, 200 for driver
  std::uint64_t seed = 1;
};

std::optional<int> ReadEnvsOptions(const std::vector<std::string>& args, EnvsOptions& o) {
  namespace po = boost::program_options;
  if (args.size() < 2 || args[0] != "generate") {
    std::cerr << kEnvsUsage;
    return 2;
  }
  o.environment = args[1];
  o.n = o.environment == "fetch" ? 120 : 200;
  po::options_description options("scalestudy envs generate");
  options.add_options()("help,h", "show this help")(
      "variant", po::value(&o.variant), "driver: extended (10 features) or original (4)")(
      "n", po::value(&o.n), "number of trajectories (driver default 200, fetch 120)")(
      "seed", po::value(&o.seed), "random seed")("out", po::value(&o.out), "output folder");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(std::vector<std::string>(args.begin() + 2, args.end()), options,
                                    vm, "scalestudy envs generate", kEnvsUsage))
    return exit_code;
  if (o.out.empty()) {
    std::cerr << "scalestudy envs generate: --out DIR is required\n";
    return 2;
  }
  return std::nullopt;
}

// The set generated and written; an exit code (said) for a wrong environment or variant.
std::optional<int> GenerateSet(const EnvsOptions& o, base::Status& status) {
  if (o.environment == "driver") {
    environments::DriverSetOptions driver;
    driver.size = o.n;
    driver.seed = o.seed;
    if (o.variant == "original") {
      driver.variant = environments::DriverVariant::kOriginal;
    } else if (o.variant != "extended") {
      std::cerr << "scalestudy envs generate: --variant: expected extended or original, got '"
                << o.variant << "'\n";
      return 2;
    }
    auto set = environments::GenerateDriverSet(driver);
    status = set.ok() ? environments::WriteDriverSet(*set, o.out) : set.status();
  } else if (o.environment == "fetch") {
    auto set = environments::GenerateFetchSet(o.n, o.seed);
    status = set.ok() ? environments::WriteFetchSet(*set, o.out) : set.status();
  } else {
    std::cerr << "scalestudy envs generate: unknown environment '" << o.environment
              << "' (expected driver or fetch)\n"
              << kEnvsUsage;
    return 2;
  }
  return std::nullopt;
}

int RunEnvs(const EnvsOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  base::Status status;
  if (auto exit_code = GenerateSet(o, status)) return *exit_code;
  if (!status.ok()) {
    std::cerr << "scalestudy envs generate " << o.environment << ": " << status.message() << "\n";
    return 1;
  }
  std::cerr << "wrote " << o.environment << " set (" << o.n << " trajectories) to " << o.out
            << " in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s\n";
  return 0;
}

}  // namespace

int EnvsCommand(const std::vector<std::string>& args) {
  EnvsOptions options;
  if (auto exit_code = ReadEnvsOptions(args, options)) return *exit_code;
  return RunEnvs(options);
}

}  // namespace scalestudy
