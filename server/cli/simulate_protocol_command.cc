// `scalestudy simulate --protocol FILE`: predicts a study's outcome from its protocol
// (protocol_simulation.h): JSON and an HTML report in --out, a table on stdout.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/bar_chart_svg.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "cli/protocol_simulation.h"
#include "learner/trajectory_set.h"

namespace scalestudy {
namespace {

namespace po = boost::program_options;
using nlohmann::json;

json Json(const AcrossReplications& a) {
  return {{"mean", std::isfinite(a.mean) ? json(a.mean) : json(nullptr)},
          {"sd", std::isfinite(a.sd) ? json(a.sd) : json(nullptr)}};
}

json ResultJson(const ProtocolSimulationResult& result) {
  json sizes = json::array();
  for (const PredictionAtSize& at : result.sizes) {
    json conditions = json::array(), tests = json::array();
    for (const PredictedCondition& c : at.conditions)
      conditions.push_back(
          {{"block_id", c.block_id},
           {"label", c.label},
           {"validation_log_likelihood_mean", Json(c.log_likelihood_mean)},
           {"validation_log_likelihood_sd_over_participants", Json(c.log_likelihood_sd)},
           {"rating_mean", Json(c.rating_mean)}});
    for (const PredictedTest& t : at.tests)
      tests.push_back({{"measure", t.measure},
                       {"a", t.a},
                       {"b", t.b},
                       {"design", t.design},
                       {"test", t.design == "within" ? "paired t-test" : "Welch's t-test"},
                       {"p_values", t.p_values},
                       {"power", t.power},
                       {"hedges_g", Json(t.hedges_g)}});
    sizes.push_back({{"participants", at.participants},
                     {"replications", at.replications},
                     {"seconds_per_replication", at.seconds_per_replication},
                     {"conditions", conditions},
                     {"tests", tests}});
  }
  json smallest = json::array();
  const auto& planned = result.sizes.front().tests;
  for (size_t t = 0; t < planned.size(); ++t)
    smallest.push_back({{"measure", planned[t].measure},
                        {"a", planned[t].a},
                        {"b", planned[t].b},
                        {"smallest_n", result.smallest_n_for_80_percent_power[t]
                                           ? json(*result.smallest_n_for_80_percent_power[t])
                                           : json(nullptr)}});
  return {{"sizes", sizes}, {"smallest_n_for_80_percent_power", smallest}};
}

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "—";
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

std::string ReportHtml(const study::Protocol& protocol, const ProtocolSimulationSpec& spec,
                       const ProtocolSimulationResult& result) {
  using analysis::XmlEscape;
  std::ostringstream html;
  html << "<!doctype html><html lang=\"en\"><meta charset=\"utf-8\"><title>Simulated: "
       << XmlEscape(protocol.title) << "</title><style>body{font-family:sans-serif;max-width:70em;"
       << "margin:2em auto;padding:0 1em}table{border-collapse:collapse;margin:1em 0}"
       << "th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}"
       << "th:first-child,td:first-child{text-align:left}</style>\n<h1>Simulated study: "
       << XmlEscape(protocol.title) << "</h1>\n<p>Simulated participants with the paper's user "
       << "model (w* uniform on the sphere, alpha* in turn from " << spec.alphas.size()
       << " values, answer noise sigma = " << spec.true_sigma
       << ") played the protocol through the server on a temporary database, " << spec.replications
       << " times per study size; each simulated study was analysed like "
       << "a real one. Ratings: the shown trajectory's relative reward under w* mapped to the 5 "
       << "labels. Power: the fraction of simulated studies with p &lt; 0.05.</p>\n";
  for (const PredictionAtSize& at : result.sizes) {
    html << "<h2>" << at.participants << " participants</h2>\n<table><tr><th>Condition</th>"
         << "<th>Validation log-likelihood (mean over replications)</th><th>s.d. over "
         << "participants</th><th>Rating</th></tr>\n";
    for (const PredictedCondition& c : at.conditions)
      html << "<tr><td>" << XmlEscape(c.label) << "</td><td>"
           << Fixed(c.log_likelihood_mean.mean, 2) << " ± " << Fixed(c.log_likelihood_mean.sd, 2)
           << "</td><td>" << Fixed(c.log_likelihood_sd.mean, 2) << "</td><td>"
           << Fixed(c.rating_mean.mean, 2) << "</td></tr>\n";
    html << "</table>\n<table><tr><th>Measure</th><th>A</th><th>B</th><th>Test</th><th>Power</th>"
         << "<th>median p</th><th>Hedges' g (mean)</th></tr>\n";
    for (const PredictedTest& t : at.tests) {
      std::vector<double> p = t.p_values;
      std::sort(p.begin(), p.end());
      const double median = p.empty() ? NAN : p[p.size() / 2];
      html << "<tr><td>" << XmlEscape(t.measure) << "</td><td>" << XmlEscape(t.a) << "</td><td>"
           << XmlEscape(t.b) << "</td><td>"
           << (t.design == "within" ? "paired t-test" : "Welch's t-test") << "</td><td>"
           << Fixed(t.power, 2) << "</td><td>" << Fixed(median, 3) << "</td><td>"
           << Fixed(t.hedges_g.mean, 2) << "</td></tr>\n";
    }
    html << "</table>\n";
  }
  html << "</html>\n";
  return html.str();
}

}  // namespace

int SimulateProtocolCommand(const std::vector<std::string>& args) {
  ProtocolSimulationSpec spec;
  std::string protocol_path, out_dir, alphas, search;
  bool quiet = false;
  po::options_description options(
      "scalestudy simulate --protocol FILE: the protocol played by simulated participants");
  options.add_options()("help,h", "show this help")(
      "protocol", po::value(&protocol_path)->required(), "the study protocol")(
      "participants", po::value(&spec.participants)->default_value(18), "planned study size N")(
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
      "out", po::value(&out_dir), "write simulation.json and report.html here")(
      "quiet,q", po::bool_switch(&quiet), "no progress bar");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy simulate")) return *exit_code;
  auto usage = [](const std::string& message) {
    std::cerr << "scalestudy simulate: " << message << "\n";
    return 2;
  };
  auto numbers = [](const std::string& text, auto& out) {
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
      if (item.empty()) continue;
      std::size_t used = 0;
      try {
        out.push_back(
            static_cast<typename std::decay_t<decltype(out)>::value_type>(std::stod(item, &used)));
      } catch (...) {
        return false;
      }
      if (used != item.size()) return false;
    }
    return true;
  };
  spec.alphas.clear();
  if (!numbers(alphas, spec.alphas))
    return usage("--alphas: expected numbers, got '" + alphas + "'");
  if (!numbers(search, spec.search_sizes))
    return usage("--search-n: expected whole numbers, got '" + search + "'");
  if (base::Status s = spec.Validate(); !s.ok()) return usage(s.message());
  auto protocol = study::LoadProtocol(protocol_path);
  if (!protocol.ok()) return usage(protocol.status().message());
  if (!std::filesystem::exists(protocol->trajectories.features))
    return usage(protocol_path + ": trajectories.features '" + protocol->trajectories.features +
                 "' does not exist; make the trajectory set first (scalestudy envs generate)");
  auto set = learner::LoadTrajectorySetCsv(protocol->trajectories.features);
  if (!set.ok()) return usage(set.status().message());
  const bool show = !quiet && isatty(STDERR_FILENO);
  std::mutex mutex;
  auto progress = [&](int done, int total) {
    if (!show) return;
    std::lock_guard lock(mutex);
    const int width = 40, filled = width * done / total;
    std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, ' ') << "] "
              << done << "/" << total << " simulated studies" << std::flush;
    if (done == total) std::cerr << "\n";
  };
  auto result = SimulateProtocol(*protocol, *set, spec, progress);
  if (!result.ok()) {
    std::cerr << "scalestudy simulate: " << result.status().message() << "\n";
    return 1;
  }
  for (const PredictionAtSize& at : result->sizes) {
    std::cout << at.participants << " participants, " << at.replications << " replications ("
              << Fixed(at.seconds_per_replication, 1) << " s each):\n";
    for (const PredictedCondition& c : at.conditions)
      std::cout << "  " << std::left << std::setw(36) << c.label << " log-likelihood "
                << Fixed(c.log_likelihood_mean.mean, 2) << " (s.d. over participants "
                << Fixed(c.log_likelihood_sd.mean, 2) << "), rating "
                << Fixed(c.rating_mean.mean, 2) << "\n";
    for (const PredictedTest& t : at.tests)
      std::cout << "  " << t.measure << ": " << t.a << " vs " << t.b << " ("
                << (t.design == "within" ? "paired" : "Welch") << "): power " << Fixed(t.power, 2)
                << ", mean g " << Fixed(t.hedges_g.mean, 2) << "\n";
  }
  if (out_dir.empty()) return 0;
  std::filesystem::create_directories(out_dir);
  json doc = {{"config",
               {{"protocol", protocol_path},
                {"participants", spec.participants},
                {"replications", spec.replications},
                {"seed", spec.seed},
                {"true_sigma", spec.true_sigma},
                {"alphas", spec.alphas},
                {"search_n", spec.search_sizes}}},
              {"results", ResultJson(*result)}};
  std::ofstream(out_dir + "/simulation.json") << doc.dump(2) << "\n";
  std::ofstream html(out_dir + "/report.html");
  html << ReportHtml(*protocol, spec, *result);
  if (!html) {
    std::cerr << "scalestudy simulate: cannot write " << out_dir << "/report.html\n";
    return 1;
  }
  std::cerr << "wrote " << out_dir << "/simulation.json and " << out_dir << "/report.html\n";
  return 0;
}

}  // namespace scalestudy
