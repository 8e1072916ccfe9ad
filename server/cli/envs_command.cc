#include <boost/program_options.hpp>
#include <chrono>
#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "environments/driver_set.h"
#include "environments/fetch.h"
#include "environments/set_files.h"

namespace scalestudy {

int EnvsCommand(const std::vector<std::string>& args) {
  namespace po = boost::program_options;
  const char* usage =
      "usage: scalestudy envs generate driver [--variant extended|original] [--n 200] [--seed S] "
      "--out DIR\n"
      "       scalestudy envs generate fetch [--n 120] [--seed S] --out DIR\n";
  if (args.size() < 2 || args[0] != "generate") {
    std::cerr << usage;
    return 2;
  }
  const std::string environment = args[1];
  std::string variant = "extended", out;
  int n = environment == "fetch" ? 120 : 200;
  std::uint64_t seed = 1;
  po::options_description options("scalestudy envs generate");
  options.add_options()("help,h", "show this help")(
      "variant", po::value(&variant), "driver: extended (10 features) or original (4)")(
      "n", po::value(&n), "number of trajectories (driver default 200, fetch 120)")(
      "seed", po::value(&seed), "random seed")("out", po::value(&out), "output folder");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(std::vector<std::string>(args.begin() + 2, args.end()), options,
                                    vm, "scalestudy envs generate", usage)) {
    return *exit_code;
  }
  if (out.empty()) {
    std::cerr << "scalestudy envs generate: --out DIR is required\n";
    return 2;
  }
  const auto start = std::chrono::steady_clock::now();
  base::Status status;
  if (environment == "driver") {
    environments::DriverSetOptions o;
    o.size = n;
    o.seed = seed;
    if (variant == "original") {
      o.variant = environments::DriverVariant::kOriginal;
    } else if (variant != "extended") {
      std::cerr << "scalestudy envs generate: --variant: expected extended or original, got '"
                << variant << "'\n";
      return 2;
    }
    auto set = environments::GenerateDriverSet(o);
    status = set.ok() ? environments::WriteDriverSet(*set, out) : set.status();
  } else if (environment == "fetch") {
    auto set = environments::GenerateFetchSet(n, seed);
    status = set.ok() ? environments::WriteFetchSet(*set, out) : set.status();
  } else {
    std::cerr << "scalestudy envs generate: unknown environment '" << environment
              << "' (expected driver or fetch)\n"
              << usage;
    return 2;
  }
  if (!status.ok()) {
    std::cerr << "scalestudy envs generate " << environment << ": " << status.message() << "\n";
    return 1;
  }
  std::cerr << "wrote " << environment << " set (" << n << " trajectories) to " << out << " in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s\n";
  return 0;
}

}  // namespace scalestudy
