#include <unistd.h>

#include <boost/program_options.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "cli/commands.h"
#include "cli/options.h"
#include "cli/simulation_experiment.h"
#include "learner/example_set.h"
#include "learner/trajectory_set.h"

namespace scalestudy {
namespace {

namespace po = boost::program_options;
using nlohmann::json;

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

json ToJson(const Summary& s) { return {{"mean", s.mean}, {"std", s.std}}; }

json ResultJson(const SimulationResult& result) {
  json conditions = json::array();
  for (const auto& c : result.conditions) {
    json iterations = json::array();
    for (const auto& it : c.iterations) {
      iterations.push_back({{"k", it.k},
                            {"alignment", ToJson(it.alignment)},
                            {"relative_reward", ToJson(it.relative_reward)},
                            {"log_likelihood", ToJson(it.log_likelihood)},
                            {"acceptance_rate", ToJson(it.acceptance_rate)},
                            {"sigma", ToJson(it.sigma)}});
    }
    conditions.push_back({{"feedback", c.feedback.name},
                          {"epsilon", c.feedback.epsilon},
                          {"algorithm", learner::ToString(c.algorithm)},
                          {"runs", c.runs},
                          {"iterations", iterations}});
  }
  return conditions;
}

void WriteCsv(const SimulationResult& result, std::ostream& out) {
  out << "feedback,epsilon,algorithm,runs,k,alignment_mean,alignment_std,relative_reward_mean,"
         "relative_reward_std,log_likelihood_mean,log_likelihood_std,acceptance_rate_mean,sigma_"
         "mean,"
         "sigma_std\n";
  out << std::setprecision(10);
  for (const auto& c : result.conditions) {
    for (const auto& it : c.iterations) {
      out << c.feedback.name << ',' << c.feedback.epsilon << ',' << learner::ToString(c.algorithm)
          << ',' << c.runs << ',' << it.k << ',' << it.alignment.mean << ',' << it.alignment.std
          << ',' << it.relative_reward.mean << ',' << it.relative_reward.std << ','
          << it.log_likelihood.mean << ',' << it.log_likelihood.std << ','
          << it.acceptance_rate.mean << ',' << it.sigma.mean << ',' << it.sigma.std << '\n';
    }
  }
}

void PrintTable(const SimulationResult& result, int iterations, std::ostream& out) {
  std::vector<int> ks = {0};
  for (int k : {5, 10, 20}) {
    if (k < iterations) ks.push_back(k);
  }
  if (iterations > 0) ks.push_back(iterations);
  out << "mean +- std over runs; alignment | relative reward | validation log-likelihood | "
         "sigma (the learner's; learned: the posterior mean)\n";
  out << std::left << std::setw(22) << "condition" << std::setw(6) << "k" << std::setw(16)
      << "alignment" << std::setw(16) << "rel. reward" << std::setw(18) << "log-likelihood"
      << "sigma\n";
  out << std::fixed << std::setprecision(2);
  for (const auto& c : result.conditions) {
    const std::string name = c.feedback.name + "-" + learner::ToString(c.algorithm);
    for (int k : ks) {
      const auto& it = c.iterations[k];
      std::ostringstream a, r, l, sg;
      a << std::fixed << std::setprecision(2) << it.alignment.mean << " +- " << it.alignment.std;
      r << std::fixed << std::setprecision(2) << it.relative_reward.mean << " +- "
        << it.relative_reward.std;
      l << std::fixed << std::setprecision(2) << it.log_likelihood.mean << " +- "
        << it.log_likelihood.std;
      sg << std::fixed << std::setprecision(3) << it.sigma.mean << " +- " << it.sigma.std;
      out << std::setw(22) << (k == ks.front() ? name : "") << std::setw(6) << k << std::setw(16)
          << a.str() << std::setw(16) << r.str() << std::setw(18) << l.str() << sg.str() << "\n";
    }
  }
}

// What `scalestudy simulate` runs, read from its command line.
struct SimulateOptions {
  std::string features;                 // --features: a CSV; "": the built-in example set
  int max_trajectories = 0;             // --max-trajectories: the set's first N; 0: all
  std::vector<std::string> feedback;    // --feedback names, as given (for the JSON's config)
  double epsilon = 0.1;                 // --epsilon: the slider step of "scale"
  std::vector<std::string> algorithms;  // --algorithm names, as given
  std::string out_path;                 // --out: JSON here, CSV beside it; "": none
  bool quiet = false;                   // --quiet: no progress bar
  SimulationSpec spec;                  // the rest; SimulationSpec::Validate checks it
};

// The options given as text, read after the command line is parsed.
struct SimulateOptionLists {
  std::string feedback, algorithms, alphas, learn_sigma;
  double learner_sigma = 0.0;
};

// The options of `scalestudy simulate`, each read into `out` or `lists`.
po::options_description SimulateOptionsDescription(SimulateOptions& out,
                                                   SimulateOptionLists& lists) {
  SimulationSpec& spec = out.spec;
  po::options_description options(
      "scalestudy simulate: the paper's simulation protocol (section 5) over a features CSV.\n"
      "To predict a study of yours instead (simulated participants playing its protocol through\n"
      "the server; power and the smallest N per planned test), run\n"
      "  scalestudy simulate --protocol FILE [options]\n"
      "whose options `scalestudy simulate --protocol --help` lists.\n\n"
      "Options of the paper's simulation");
  options.add_options()("help,h", "show this help")(
      "features", po::value(&out.features),
      "features CSV (header of feature names, optional first column 'id'); "
      "default: a built-in 120 x 4 example set")(
      "max-trajectories", po::value(&out.max_trajectories)->default_value(0),
      "use only the first N trajectories of the set (0: all)")(
      "feedback", po::value(&lists.feedback)->default_value("scale,soft_choice"),
      "comma-separated feedback types: scale (step --epsilon), soft_choice (epsilon 1), strict "
      "(2)")("epsilon", po::value(&out.epsilon)->default_value(0.1, "0.1"),
             "slider step of 'scale' feedback")(
      "algorithm", po::value(&lists.algorithms)->default_value("information,regret,random"),
      "comma-separated query strategies: information, regret, random")(
      "users", po::value(&spec.users)->default_value(10), "number of hidden users w*")(
      "alphas", po::value(&lists.alphas)->default_value("0.25,0.5,0.75,1"),
      "comma-separated alpha* values; every user is run with each")(
      "sigma", po::value(&spec.sigma)->default_value(0.1, "0.1"),
      "the users' answer noise sigma (also the learner's, unless --learner-sigma or "
      "--learn-sigma)")("learner-sigma", po::value(&lists.learner_sigma),
                        "the learner's fixed sigma, when it differs from the users' noise")(
      "learn-sigma", po::value(&lists.learn_sigma),
      "MIN:MAX: learn sigma online, log-uniform prior on [MIN, MAX] (e.g. 0.05:1)")(
      "iterations", po::value(&spec.iterations)->default_value(20), "queries per run (K)")(
      "samples", po::value(&spec.sampler.num_samples)->default_value(200),
      "posterior samples kept (M)")(
      "burn-in", po::value(&spec.sampler.burn_in)->default_value(1000), "MH burn-in steps")(
      "thinning", po::value(&spec.sampler.thinning)->default_value(50), "MH thinning")(
      "step-size", po::value(&spec.sampler.step_size)->default_value(0.05, "0.05"),
      "initial MH random-walk step")(
      "adapt-step", po::value(&spec.sampler.adapt_step)->default_value(true, "true"),
      "adapt the MH step during burn-in towards 30% acceptance (true/false)")(
      "antipodal", po::value(&spec.sampler.antipodal_probability)->default_value(0.1, "0.1"),
      "probability of an antipodal (-w) MH proposal")(
      "move-sweeps",
      po::value(&spec.sampler.move_sweeps)->default_value(learner::SamplerOptions{}.move_sweeps),
      "resample-move sweeps per answer (0: a new chain after every answer)")(
      "validation", po::value(&spec.validation_queries)->default_value(20),
      "random validation queries per user, answered with scale feedback (epsilon 0.1)")(
      "seed", po::value(&spec.seed)->default_value(1), "random seed")(
      "threads",
      po::value(&spec.threads)->default_value(std::max(1u, std::thread::hardware_concurrency())),
      "worker threads (the result does not depend on it)")(
      "out", po::value(&out.out_path), "write results as JSON to this file, and a CSV beside it")(
      "quiet,q", po::bool_switch(&out.quiet), "no progress bar");
  return options;
}

// --feedback's names into spec.feedback; an exit code for an unknown one.
std::optional<int> ReadFeedbackTypes(const std::string& list, SimulateOptions& out) {
  out.feedback = SplitList(list);
  for (const auto& name : out.feedback) {
    if (name == "scale") {
      out.spec.feedback.push_back({name, out.epsilon});
    } else if (name == "soft_choice" || name == "soft") {  // "soft": the name before 0.2
      out.spec.feedback.push_back({"soft_choice", 1.0});
    } else if (name == "strict") {
      out.spec.feedback.push_back({name, 2.0});
    } else {
      return CommandError(
          "simulate",
          "--feedback: unknown type '" + name + "' (expected scale, soft_choice or strict)", 2);
    }
  }
  return std::nullopt;
}

// --learn-sigma's MIN:MAX.
std::optional<learner::SigmaPrior> ReadSigmaRange(const std::string& text) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos) return std::nullopt;
  const std::string lo = text.substr(0, colon), hi = text.substr(colon + 1);
  char* end_min = nullptr;
  char* end_max = nullptr;
  learner::SigmaPrior prior;
  prior.min = std::strtod(lo.c_str(), &end_min);
  prior.max = std::strtod(hi.c_str(), &end_max);
  if (lo.empty() || hi.empty() || *end_min != '\0' || *end_max != '\0') return std::nullopt;
  return prior;
}

// The text options into `out`; an exit code after a usage error.
std::optional<int> ReadSimulateLists(const SimulateOptionLists& lists, const po::variables_map& vm,
                                     SimulateOptions& out) {
  SimulationSpec& spec = out.spec;
  if (auto exit_code = ReadFeedbackTypes(lists.feedback, out)) return exit_code;
  out.algorithms = SplitList(lists.algorithms);
  for (const auto& name : out.algorithms) {
    auto strategy = learner::ParseQueryStrategy(name);
    if (!strategy.ok())
      return CommandError("simulate", "--algorithm: " + strategy.status().message(), 2);
    spec.algorithms.push_back(*strategy);
  }
  spec.alphas.clear();
  for (const auto& item : SplitList(lists.alphas)) {
    char* end = nullptr;
    const double alpha = std::strtod(item.c_str(), &end);
    if (end != item.c_str() + item.size())
      return CommandError("simulate", "--alphas: '" + item + "' is not a number", 2);
    spec.alphas.push_back(alpha);
  }
  if (vm.count("learner-sigma")) spec.learner_sigma = lists.learner_sigma;
  if (vm.count("learn-sigma")) {
    spec.learned_sigma = ReadSigmaRange(lists.learn_sigma);
    if (!spec.learned_sigma)
      return CommandError(
          "simulate",
          "--learn-sigma: expected MIN:MAX, e.g. 0.05:1, got '" + lists.learn_sigma + "'", 2);
  }
  return std::nullopt;
}

// Reads `args` into `out`; an exit code when the command should stop now (0 after --help, 2 after
// a usage error, printed with the option's name).
std::optional<int> ReadSimulateOptions(const std::vector<std::string>& args, SimulateOptions& out) {
  SimulateOptionLists lists;
  const po::options_description options = SimulateOptionsDescription(out, lists);
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy simulate")) return exit_code;
  if (auto exit_code = ReadSimulateLists(lists, vm, out)) return exit_code;
  if (out.max_trajectories < 0)
    return CommandError("simulate", "--max-trajectories: must be at least 0", 2);
  if (base::Status s = out.spec.Validate(); !s.ok())
    return CommandError("simulate", "--" + s.message(), 2);
  return std::nullopt;
}

// The trajectory set: the CSV or the built-in example, cut to --max-trajectories.
base::StatusOr<learner::TrajectorySet> LoadSet(const SimulateOptions& options) {
  auto loaded = options.features.empty()
                    ? base::StatusOr<learner::TrajectorySet>(learner::MakeExampleTrajectorySet())
                    : learner::LoadTrajectorySetCsv(options.features);
  if (!loaded.ok()) return loaded.status();
  const int keep = options.max_trajectories;
  if (keep <= 0 || keep >= loaded->size()) return loaded;
  std::vector<std::string> ids(loaded->ids().begin(), loaded->ids().begin() + keep);
  auto truncated = learner::TrajectorySet::Create(loaded->features().topRows(keep),
                                                  loaded->feature_names(), std::move(ids));
  if (!truncated.ok())
    return base::Status::InvalidArgument("max-trajectories",
                                         "--max-trajectories: " + truncated.status().message());
  return truncated;
}

// --out: the configuration and the results as JSON, and the CSV beside it.
base::Status WriteOutputs(const SimulateOptions& options, const learner::TrajectorySet& set,
                          const SimulationResult& result) {
  const SimulationSpec& spec = options.spec;
  json config = {
      {"features", options.features.empty() ? "built-in example" : options.features},
      {"trajectories", set.size()},
      {"dimension", set.dimension()},
      {"feedback", options.feedback},
      {"epsilon", options.epsilon},
      {"algorithms", options.algorithms},
      {"users", spec.users},
      {"alphas", spec.alphas},
      {"sigma", spec.sigma},
      {"learner_sigma",
       spec.learned_sigma ? json("learned") : json(spec.learner_sigma.value_or(spec.sigma))},
      {"learn_sigma_prior", spec.learned_sigma ? json{{"kind", "log_uniform"},
                                                      {"min", spec.learned_sigma->min},
                                                      {"max", spec.learned_sigma->max}}
                                               : json(nullptr)},
      {"iterations", spec.iterations},
      {"samples", spec.sampler.num_samples},
      {"burn_in", spec.sampler.burn_in},
      {"thinning", spec.sampler.thinning},
      {"step_size", spec.sampler.step_size},
      {"adapt_step", spec.sampler.adapt_step},
      {"antipodal_probability", spec.sampler.antipodal_probability},
      {"move_sweeps", spec.sampler.move_sweeps},
      {"validation", spec.validation_queries},
      {"seed", spec.seed}};
  json doc = {{"config", config},
              {"run", {{"threads", spec.threads}, {"wall_time_seconds", result.wall_time_seconds}}},
              {"results", ResultJson(result)}};
  std::ofstream json_out(options.out_path);
  json_out << doc.dump(2) << "\n";
  std::filesystem::path csv_path(options.out_path);
  csv_path.replace_extension(".csv");
  std::ofstream csv_out(csv_path);
  WriteCsv(result, csv_out);
  if (!json_out || !csv_out)
    return base::Status::Error("cannot write " + options.out_path + " or " + csv_path.string());
  std::cerr << "wrote " << options.out_path << " and " << csv_path.string() << "\n";
  return base::Status::Ok();
}

int RunSimulate(const SimulateOptions& options) {
  auto fail = [](const base::Status& status) {
    std::cerr << "scalestudy simulate: " << status.message() << "\n";
    return status.code() == base::StatusCode::kInvalidArgument ? 2 : 1;
  };
  auto set = LoadSet(options);
  if (!set.ok()) return fail(set.status());
  const SimulationSpec& spec = options.spec;
  const bool show_progress = !options.quiet && isatty(STDERR_FILENO);
  std::mutex progress_mutex;
  auto progress = [&](int done, int total) {
    if (!show_progress) return;
    std::lock_guard lock(progress_mutex);
    const int width = 40;
    const int filled = width * done / total;
    std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, ' ') << "] "
              << done << "/" << total << " runs" << std::flush;
    if (done == total) std::cerr << "\n";
  };
  std::cerr << "simulating " << spec.users << " users x " << spec.alphas.size() << " alphas x "
            << spec.feedback.size() << " feedback types x " << spec.algorithms.size()
            << " algorithms on " << set->size() << " trajectories x " << set->dimension()
            << " features ("
            << (options.features.empty() ? "built-in example set" : options.features) << ")\n";
  auto result = RunSimulation(*set, spec, progress);
  if (!result.ok()) return fail(result.status());
  PrintTable(*result, spec.iterations, std::cout);
  std::cout << "wall time: " << std::fixed << std::setprecision(1) << result->wall_time_seconds
            << " s on " << spec.threads << " threads\n";
  if (options.out_path.empty()) return 0;
  if (base::Status s = WriteOutputs(options, *set, *result); !s.ok()) return fail(s);
  return 0;
}

}  // namespace

int SimulateCommand(const std::vector<std::string>& args) {
  for (const std::string& arg : args)  // a study protocol instead of the paper's grid
    if (arg == "--protocol" || arg.rfind("--protocol=", 0) == 0)
      return SimulateProtocolCommand(args);
  SimulateOptions options;
  if (auto exit_code = ReadSimulateOptions(args, options)) return *exit_code;
  return RunSimulate(options);
}

}  // namespace scalestudy
