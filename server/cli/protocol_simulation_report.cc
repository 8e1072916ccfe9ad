#include "cli/protocol_simulation_report.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "analysis/bar_chart_svg.h"

namespace scalestudy {
namespace {

using analysis::XmlEscape;
using nlohmann::json;

json Json(const AcrossReplications& a) {
  return {{"mean", std::isfinite(a.mean) ? json(a.mean) : json(nullptr)},
          {"sd", std::isfinite(a.sd) ? json(a.sd) : json(nullptr)}};
}

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "—";
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

std::string TestName(const PredictedTest& t) {
  return t.design == "within" ? "paired t-test" : "Welch's t-test";
}

double MedianOf(std::vector<double> values) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace

json ProtocolSimulationJson(const ProtocolSimulationResult& result) {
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
                       {"test", TestName(t)},
                       {"p_values", t.p_values},
                       {"power", t.power},
                       {"power_ci95", {t.power_low, t.power_high}},
                       {"hedges_g", Json(t.hedges_g)}});
    json planned = json::array();
    for (const PredictedPlanned& t : at.planned)
      planned.push_back({{"id", t.id},
                         {"hypothesis", t.hypothesis},
                         {"supported", t.supported},
                         {"power", t.power.estimate},
                         {"power_ci95", {t.power.low, t.power.high}},
                         {"hedges_g", Json(t.hedges_g)}});
    json checks = json::array();
    for (const PredictedAttentionCheck& c : at.attention_checks)
      checks.push_back({{"block_id", c.block_id},
                        {"check_index", c.check_index},
                        {"expect", c.expect},
                        {"tolerance", c.tolerance},
                        {"answered", c.answered},
                        {"passed", c.passed},
                        {"pass_rate", c.answered > 0 ? json(c.pass_rate()) : json(nullptr)}});
    sizes.push_back({{"participants", at.participants},
                     {"replications", at.replications},
                     {"seconds_per_replication", at.seconds_per_replication},
                     {"conditions", conditions},
                     {"tests", tests},
                     {"planned", planned},
                     {"attention_checks", checks}});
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

namespace {

// The report's parts, in order, each written to `html`.
void WriteReportIntro(std::ostream& html, const study::Protocol& protocol,
                      const ProtocolSimulationSpec& spec) {
  html << "<!doctype html><html lang=\"en\"><meta charset=\"utf-8\"><meta name=\"viewport\" "
       << "content=\"width=device-width, initial-scale=1\"><title>Simulated: "
       << XmlEscape(protocol.title) << "</title><style>body{font-family:sans-serif;max-width:70em;"
       << "margin:2em auto;padding:0 1em}table{border-collapse:collapse}"
       << ".scroll{overflow-x:auto;margin:1em 0}figure{margin:1em 0}th.size{white-space:nowrap}"
       << "th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}"
       << "th.text,td.text{text-align:left}svg{max-width:100%;height:auto}</style>\n"
       << "<h1>Simulated study: " << XmlEscape(protocol.title) << "</h1>\n<p>Simulated "
       << "participants with the paper's user model (w* uniform on the sphere, alpha* in turn from "
       << spec.alphas.size() << " values, answer noise sigma = " << spec.true_sigma
       << ") played the protocol through the server on a temporary database, " << spec.replications
       << " times per study size (seed " << spec.seed << "); each simulated study was analysed "
       << "like a real one. Ratings: the shown trajectory's relative reward under w* mapped to the "
       << "5 labels. Power: the fraction of simulated studies with p &lt; 0.05 (a planned "
       << "comparison: in its direction, after the plan's correction), with its 95 % Monte Carlo "
       << "interval. The simulated survey answers are random, so the survey tests say nothing. "
       << "N is the study's total"
       << (protocol.conditions.empty()
               ? std::string(" (every participant answers every block).")
               : " over its " + std::to_string(protocol.conditions.size()) +
                     " between-subject conditions, assigned in turn (about N / " +
                     std::to_string(protocol.conditions.size()) + " each).")
       << "</p>\n";
}

// The planned size's log-likelihood per condition, as a real study of that size would plot it.
void WritePlannedFigure(std::ostream& html, const PredictionAtSize& planned) {
  analysis::BarChart chart{"Predicted validation log-likelihood, " +
                               std::to_string(planned.participants) + " participants",
                           "log-likelihood",
                           {},
                           std::nullopt,
                           std::nullopt};
  for (const PredictedCondition& c : planned.conditions)
    chart.bars.push_back({c.label, c.log_likelihood_mean.mean,
                          c.log_likelihood_sd.mean / std::sqrt(planned.participants), 0});
  html << "<figure>" << analysis::BarChartSvg(chart) << "<figcaption>Mean over the replications; "
       << "the whisker is the standard error a study of " << planned.participants
       << " would show (the s.d. over participants / &#8730;N).</figcaption></figure>\n";
}

void WritePowerBySize(std::ostream& html, const ProtocolSimulationResult& result) {
  const PredictionAtSize& planned = result.sizes.front();
  // Power by size, ascending, and the smallest size reaching 80 %.
  std::vector<const PredictionAtSize*> ascending;
  for (const PredictionAtSize& at : result.sizes) ascending.push_back(&at);
  std::sort(ascending.begin(), ascending.end(),
            [](auto* x, auto* y) { return x->participants < y->participants; });
  html << "<h2>Power by study size</h2>\n<div class=\"scroll\"><table><tr><th "
          "class=\"text\">Measure</th>"
       << "<th class=\"text\">A</th><th class=\"text\">B</th><th class=\"text\">Test</th>";
  for (const PredictionAtSize* at : ascending)
    html << "<th class=\"size\">N = " << at->participants << "</th>";
  html << "<th>Smallest N with 80 %</th></tr>\n";
  for (size_t t = 0; t < planned.tests.size(); ++t) {
    const PredictedTest& test = planned.tests[t];
    html << "<tr><td class=\"text\">" << XmlEscape(test.measure) << "</td><td class=\"text\">"
         << XmlEscape(test.a) << "</td><td class=\"text\">" << XmlEscape(test.b)
         << "</td><td class=\"text\">" << TestName(test) << "</td>";
    for (const PredictionAtSize* at : ascending) {
      const PredictedTest* found = FindTest(*at, test);
      html << "<td>" << (found ? Fixed(found->power, 2) : "—") << "</td>";
    }
    const std::optional<int> smallest = result.smallest_n_for_80_percent_power[t];
    html << "<td>"
         << (smallest ? std::to_string(*smallest)
                      : "more than " + std::to_string(ascending.back()->participants))
         << "</td></tr>\n";
  }
  html << "</table></div>\n";
}

void WriteAttentionChecks(std::ostream& html, const ProtocolSimulationSpec& spec,
                          const PredictionAtSize& planned) {
  // How often honest participants pass each attention check: a check most of them fail excludes
  // attentive people.
  if (planned.attention_checks.empty()) return;
  html << "<h2>Attention checks</h2>\n<p>The share of the simulated participants (answering "
       << "honestly, with noise sigma = " << spec.true_sigma << ") who passed each check, over "
       << "all replications of the planned size. A check expecting \"equal\" passes within its "
       << "tolerance of the slider's centre.</p>\n<div class=\"scroll\"><table><tr><th "
       << "class=\"text\">Block</th><th>Check</th><th class=\"text\">Expects</th><th>Tolerance"
       << "</th><th>Answered</th><th>Pass rate</th></tr>\n";
  for (const PredictedAttentionCheck& c : planned.attention_checks)
    html << "<tr><td class=\"text\">" << XmlEscape(c.block_id) << "</td><td>" << c.check_index + 1
         << "</td><td class=\"text\">" << XmlEscape(c.expect) << "</td><td>"
         << (c.expect == "equal" ? Fixed(c.tolerance, 2) : "—") << "</td><td>" << c.answered
         << "</td><td>" << (c.answered > 0 ? Fixed(c.pass_rate(), 2) : "—") << "</td></tr>\n";
  html << "</table></div>\n";
}

// Each size's conditions and tests.
void WriteSizes(std::ostream& html, const ProtocolSimulationResult& result) {
  const PredictionAtSize& planned = result.sizes.front();
  for (const PredictionAtSize& at : result.sizes) {
    html << "<h2>" << at.participants << " participants"
         << (&at == &planned ? " (the planned size)" : "")
         << "</h2>\n<div class=\"scroll\"><table><tr>"
         << "<th class=\"text\">Condition</th><th>Validation log-likelihood (mean &#177; s.d. "
         << "over replications)</th><th>s.d. over participants</th><th>Rating</th></tr>\n";
    for (const PredictedCondition& c : at.conditions)
      html << "<tr><td class=\"text\">" << XmlEscape(c.label) << "</td><td>"
           << Fixed(c.log_likelihood_mean.mean, 2) << " &#177; "
           << Fixed(c.log_likelihood_mean.sd, 2) << "</td><td>"
           << Fixed(c.log_likelihood_sd.mean, 2) << "</td><td>" << Fixed(c.rating_mean.mean, 2)
           << "</td></tr>\n";
    html << "</table></div>\n<div class=\"scroll\"><table><tr><th class=\"text\">Measure</th>"
         << "<th class=\"text\">A</th>"
         << "<th class=\"text\">B</th><th class=\"text\">Test</th><th>Power</th><th>median p</th>"
         << "<th>Hedges' g (mean)</th></tr>\n";
    for (const PredictedTest& t : at.tests)
      html << "<tr><td class=\"text\">" << XmlEscape(t.measure) << "</td><td class=\"text\">"
           << XmlEscape(t.a) << "</td><td class=\"text\">" << XmlEscape(t.b)
           << "</td><td class=\"text\">" << TestName(t) << "</td><td>" << Fixed(t.power, 2)
           << "</td><td>" << Fixed(MedianOf(t.p_values), 3) << "</td><td>"
           << Fixed(t.hedges_g.mean, 2) << "</td></tr>\n";
    html << "</table></div>\n";
  }
}

}  // namespace

std::string ProtocolSimulationReportHtml(const study::Protocol& protocol,
                                         const ProtocolSimulationSpec& spec,
                                         const ProtocolSimulationResult& result) {
  std::ostringstream html;
  WriteReportIntro(html, protocol, spec);
  WritePlannedFigure(html, result.sizes.front());
  WritePowerBySize(html, result);
  WriteAttentionChecks(html, spec, result.sizes.front());
  WriteSizes(html, result);
  html << "</html>\n";
  return html.str();
}

std::string ProtocolSimulationSummary(const ProtocolSimulationResult& result) {
  std::ostringstream out;
  for (const PredictionAtSize& at : result.sizes) {
    out << at.participants << " participants in total, " << at.replications << " replications ("
        << Fixed(at.seconds_per_replication, 1) << " s each):\n";
    for (const PredictedCondition& c : at.conditions)
      out << "  " << std::left << std::setw(36) << c.label << std::right << " log-likelihood "
          << Fixed(c.log_likelihood_mean.mean, 2) << " (s.d. over participants "
          << Fixed(c.log_likelihood_sd.mean, 2) << "), rating " << Fixed(c.rating_mean.mean, 2)
          << "\n";
    for (const PredictedTest& t : at.tests)
      out << "  " << t.measure << ": " << t.a << " vs " << t.b << " ("
          << (t.design == "within" ? "paired" : "Welch") << "): power " << Fixed(t.power, 2) << " ["
          << Fixed(t.power_low, 2) << ", " << Fixed(t.power_high, 2) << "], mean g "
          << Fixed(t.hedges_g.mean, 2) << "\n";
    for (const PredictedPlanned& t : at.planned)
      out << "  planned " << t.id << " (as the protocol's analysis plans it): power "
          << Fixed(t.power.estimate, 2) << " [" << Fixed(t.power.low, 2) << ", "
          << Fixed(t.power.high, 2) << "], mean g " << Fixed(t.hedges_g.mean, 2) << "\n";
    for (const PredictedAttentionCheck& c : at.attention_checks) {
      out << "  attention check " << c.check_index + 1 << " of " << c.block_id << " (expects "
          << c.expect;
      if (c.expect == "equal") out << ", tolerance " << Fixed(c.tolerance, 2);
      out << "): passed by " << (c.answered > 0 ? Fixed(c.pass_rate(), 2) : "—") << " of "
          << c.answered << " honest answers\n";
    }
  }
  if (result.sizes.size() > 1) {
    int largest = 0;
    for (const PredictionAtSize& at : result.sizes) largest = std::max(largest, at.participants);
    out << "smallest N with 80 % power:\n";
    const auto& planned = result.sizes.front().tests;
    for (size_t t = 0; t < planned.size(); ++t) {
      const std::optional<int> smallest = result.smallest_n_for_80_percent_power[t];
      out << "  " << planned[t].measure << ": " << planned[t].a << " vs " << planned[t].b << ": "
          << (smallest ? std::to_string(*smallest) : "more than " + std::to_string(largest))
          << "\n";
    }
  }
  return out.str();
}

}  // namespace scalestudy
