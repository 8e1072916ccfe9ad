#include "analysis/analysis_report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "analysis/bar_chart_svg.h"
#include "study/analysis_plan.h"

namespace scalestudy::analysis {
namespace {

// "Protocol version 2." or "Protocol versions 1, 2 pooled (they differ: ...)."
std::string VersionsSentence(const StudyAnalysis& analysis) {
  const auto& versions = analysis.protocol_versions;
  std::string list;
  for (size_t i = 0; i < versions.size(); ++i)
    list += (i ? ", " : "") + std::to_string(versions[i]);
  std::string sentence = (versions.size() == 1 ? "Protocol version " : "Protocol versions ") + list;
  if (analysis.pooled_difference)
    sentence += " pooled although their learning or validation differs (" +
                XmlEscape(*analysis.pooled_difference) + ")";
  return sentence + ".";
}

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "&#8211;";
  char text[32];
  std::snprintf(text, sizeof(text), "%.*f", digits, v);
  return text;
}

std::string PValue(double p) {
  if (!std::isfinite(p)) return "&#8211;";
  if (p < 0.001) return "&lt; .001";
  char text[32];
  std::snprintf(text, sizeof(text), "%.3f", p);
  return text;
}

std::string MeasureName(const std::string& measure) {
  if (measure == "log_likelihood") return "Validation log-likelihood";
  if (measure == "rating") return "Rating of the learned optimum";
  return "Post-survey";
}

std::string Escaped(const std::string& text) { return XmlEscape(text); }

std::string PreregistrationHtml(const StudyAnalysis& analysis) {
  std::ostringstream html;
  html << "<h2>Preregistration</h2>\n";
  const auto& check = analysis.preregistration;
  if (!check) {
    html << "<p>No preregistration was given (<code>analyze --preregistration FILE</code>, the "
         << "preregistration.md that <code>simulate --protocol</code> wrote).</p>\n";
    return html.str();
  }
  if (check->as_preregistered) {
    html << "<p><strong>As preregistered</strong>: every analysed participant was served the "
         << "protocol of " << Escaped(check->file) << " (SHA-256 <code>" << Escaped(check->sha256)
         << "</code>).</p>\n";
    return html.str();
  }
  html << "<p><strong>Deviations from the preregistration</strong> " << Escaped(check->file)
       << " (protocol SHA-256 <code>" << Escaped(check->sha256) << "</code>):</p>\n<ul>\n";
  for (const auto& d : check->deviations) html << "<li>" << Escaped(d) << "</li>\n";
  html << "</ul>\n";
  return html.str();
}

std::string ExclusionsHtml(const StudyAnalysis& analysis) {
  std::ostringstream html;
  html << "<h2>Exclusions</h2>\n<p>" << analysis.excluded.size() << " of "
       << analysis.participants_before_exclusions << " participants excluded"
       << (analysis.plan ? " by the protocol's rules" : " (the default rule: previews)") << "; "
       << analysis.participants.size() << " analysed.</p>\n";
  if (analysis.excluded.empty()) return html.str();
  html << "<table><tr><th>Participant</th><th>Label</th><th>Prolific id</th><th>Reasons</th>"
       << "</tr>\n";
  for (const auto& e : analysis.excluded) {
    std::string reasons;
    for (const auto& r : e.reasons) reasons += (reasons.empty() ? "" : "; ") + r;
    html << "<tr><td>" << e.participant_id << "</td><td>" << Escaped(e.label.value_or(""))
         << "</td><td>" << Escaped(e.prolific_pid.value_or("")) << "</td>"
         << "<td style=\"text-align: left\">" << Escaped(reasons) << "</td></tr>\n";
  }
  html << "</table>\n";
  return html.str();
}

// The planned comparisons of `analysis`; `caption` names whose participants.
std::string PlannedTableHtml(const StudyAnalysis& analysis, const std::string& caption) {
  std::ostringstream html;
  html << "<table><caption>" << Escaped(caption) << "</caption><tr><th>Id</th><th>Hypothesis</th>"
       << "<th>Test</th><th>Direction</th><th>n</th><th>mean(A - B)</th><th>t</th><th>df</th>"
       << "<th>p</th><th>p adjusted</th><th>Hedges' g [95 % CI]</th><th>Result</th></tr>\n";
  for (const auto& r : analysis.planned) {
    html << "<tr><td>" << Escaped(r.plan.id) << "</td><td style=\"text-align: left\">"
         << Escaped(r.plan.hypothesis) << "</td>";
    if (!r.comparison) {
      html << "<td colspan=\"10\">not tested: fewer than 2 values in a group</td></tr>\n";
      continue;
    }
    const Comparison& c = *r.comparison;
    const bool within = c.design == "within";
    html << "<td>" << (within ? "paired t-test" : "Welch's t-test") << "</td><td>"
         << study::ToString(r.plan.sided) << "</td><td>"
         << (within ? std::to_string(c.test.n_a)
                    : std::to_string(c.test.n_a) + " + " + std::to_string(c.test.n_b))
         << "</td><td>" << Fixed(c.test.mean_difference, 3) << "</td><td>" << Fixed(c.test.t, 3)
         << "</td><td>" << Fixed(c.test.degrees_of_freedom, within ? 0 : 1) << "</td><td>"
         << PValue(r.p_value) << "</td><td>" << PValue(r.p_adjusted) << "</td><td>"
         << Fixed(c.effect.g, 2) << " [" << Fixed(c.effect.low, 2) << ", "
         << Fixed(c.effect.high, 2) << "]</td><td>"
         << (r.significant ? "supported" : "not supported") << "</td></tr>\n";
  }
  html << "</table>\n";
  return html.str();
}

std::string PlannedHtml(const StudyAnalysis& analysis, const StudyAnalysis* sensitivity) {
  if (!analysis.plan) return "";
  std::ostringstream html;
  html << "<h2>Planned comparisons</h2>\n<p>As the protocol's <code>analysis</code> section "
       << "plans them: each in its direction, p-values adjusted by "
       << study::ToString(analysis.plan->correction) << " over the " << analysis.planned.size()
       << " planned comparisons, supported where the adjusted p &lt; " << analysis.plan->alpha
       << ".</p>\n"
       << PlannedTableHtml(analysis, std::to_string(analysis.participants.size()) +
                                         " participants after exclusions");
  if (sensitivity)
    html << "<h3>Sensitivity analysis</h3>\n"
         << PlannedTableHtml(*sensitivity, "every participant (" +
                                               std::to_string(sensitivity->participants.size()) +
                                               ", no exclusions: analyze --include-all)");
  return html.str();
}

}  // namespace

std::vector<Figure> AnalysisFigures(const StudyAnalysis& analysis) {
  std::vector<Figure> figures;
  BarChart ll{
      "(a) Validation log-likelihood", "log P(D_validation | D)", {}, std::nullopt, std::nullopt};
  BarChart rating{
      "(b) The learned optimum fits my preferences", "Likert rating (1-5)", {}, 0.0, 5.0};
  for (const auto& c : analysis.conditions) {
    ll.bars.push_back({c.condition.label, c.log_likelihood.mean, c.log_likelihood.standard_error});
    rating.bars.push_back({c.condition.label, c.rating.mean, c.rating.standard_error});
  }
  figures.push_back({"figure_a_log_likelihood.svg", BarChartSvg(ll)});
  figures.push_back({"figure_b_rating.svg", BarChartSvg(rating)});
  if (!analysis.survey.empty()) {
    BarChart survey{"(c) Post-survey", "rating (1-5)", {}, 0.0, 5.0};
    int group = 0;
    for (size_t i = 0; i < analysis.survey.size(); ++i) {
      const SurveySummary& s = analysis.survey[i];
      if (i > 0 && s.group != analysis.survey[i - 1].group) ++group;
      survey.bars.push_back({s.field, s.value.mean, s.value.standard_error, group});
    }
    figures.push_back({"figure_c_survey.svg", BarChartSvg(survey)});
  }
  return figures;
}

namespace {

// The report's head: the title, the styles and the opening paragraph.
void WriteReportHead(std::ostream& html, const StudyAnalysis& analysis) {
  html << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>"
       << XmlEscape(analysis.title) << " - analysis</title>\n<style>"
       << "body{font-family:sans-serif;margin:2em;max-width:75em;color:#222}"
       << "table{border-collapse:collapse;margin:1em 0}"
       << "th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}"
       << "th:first-child,td:first-child{text-align:left}"
       << ".figures{display:flex;flex-wrap:wrap;gap:1em}figure{margin:0}</style></head><body>\n"
       << "<h1>" << XmlEscape(analysis.title) << "</h1>\n<p>Study <code>"
       << XmlEscape(analysis.study_id) << "</code>: " << analysis.participants.size()
       << " participants analysed. Values are mean &#177; standard error over participants; "
       << "the validation log-likelihood is log P(D<sub>validation</sub> | D) under the "
       << "posterior learned from each block's answers (Wilde et al. 2021, section 6). "
       << "Features: "
       << (analysis.feature_normalization == learner::FeatureScaling::kNone
               ? std::string("as given (not normalized)")
               : "normalized (" + std::string(learner::ToString(analysis.feature_normalization)) +
                     ") before learning")
       << ". " << VersionsSentence(analysis) << "</p>\n"
       << "<div class=\"figures\">\n";
}

// The conditions' table rows, and the post-survey's table.
void WriteConditionsAndSurvey(std::ostream& html, const StudyAnalysis& analysis) {
  for (const auto& c : analysis.conditions)
    html << "<tr><td>" << XmlEscape(c.condition.label) << "</td><td>"
         << XmlEscape(c.condition.block_id) << "</td><td>" << c.log_likelihood.n << "</td><td>"
         << Fixed(c.log_likelihood.mean, 3) << "</td><td>"
         << Fixed(c.log_likelihood.standard_error, 3) << "</td><td>" << c.rating.n << "</td><td>"
         << Fixed(c.rating.mean, 2) << "</td><td>" << Fixed(c.rating.standard_error, 2)
         << "</td></tr>\n";
  html << "</table>\n";
  if (!analysis.survey.empty()) {
    html << "<h2>Post-survey</h2>\n<table><tr><th>Question</th><th>Field</th><th>n</th>"
         << "<th>Mean</th><th>s.e.</th></tr>\n";
    for (const auto& s : analysis.survey)
      html << "<tr><td>" << XmlEscape(s.label) << "</td><td>" << XmlEscape(s.field) << "</td><td>"
           << s.value.n << "</td><td>" << Fixed(s.value.mean, 2) << "</td><td>"
           << Fixed(s.value.standard_error, 2) << "</td></tr>\n";
    html << "</table>\n";
  }
}

// Every comparison's t-test (exploratory when the protocol has a plan).
void WriteTests(std::ostream& html, const StudyAnalysis& analysis) {
  html << (analysis.plan ? "<h2>Exploratory t-tests</h2>\n<p>Not planned: every pair, without "
                           "correction. "
                         : "<h2>t-tests</h2>\n<p>")
       << "Blocks that the same participants answered are compared within "
       << "participants (paired-sample t-test, as the paper); blocks in different between-subject "
       << "conditions are compared between participants (Welch's t-test, which does not assume "
       << "equal variances). Hedges' g is the standardised mean difference (paired: of the "
       << "differences), with an approximate 95 % interval.</p>\n"
       << "<table><tr><th>Measure</th><th>A</th><th>B</th><th>Test</th><th>n</th>"
       << "<th>mean(A - B)</th><th>t</th><th>df</th><th>p (two-sided)</th>"
       << "<th>Hedges' g [95 % CI]</th><th>Why this test</th></tr>\n";
  for (const auto& c : analysis.comparisons) {
    const bool within = c.design == "within";
    html << "<tr><td>" << MeasureName(c.measure) << "</td><td>" << XmlEscape(c.a) << "</td><td>"
         << XmlEscape(c.b) << "</td><td>" << (within ? "paired t-test" : "Welch's t-test")
         << "</td><td>"
         << (within ? std::to_string(c.test.n_a)
                    : std::to_string(c.test.n_a) + " + " + std::to_string(c.test.n_b))
         << "</td><td>" << Fixed(c.test.mean_difference, 3) << "</td><td>" << Fixed(c.test.t, 3)
         << "</td><td>" << Fixed(c.test.degrees_of_freedom, within ? 0 : 1) << "</td><td>"
         << PValue(c.test.p_value) << "</td><td>" << Fixed(c.effect.g, 2) << " ["
         << Fixed(c.effect.low, 2) << ", " << Fixed(c.effect.high, 2) << "]</td>"
         << "<td style=\"text-align: left\">" << XmlEscape(c.reason) << "</td></tr>\n";
  }
  html << "</table>\n";
}

}  // namespace

std::string ReportHtml(const StudyAnalysis& analysis, const std::vector<Figure>& figures,
                       const StudyAnalysis* sensitivity) {
  std::ostringstream html;
  WriteReportHead(html, analysis);
  for (const auto& f : figures) html << "<figure>" << f.svg << "</figure>\n";
  html << "</div>\n"
       << PreregistrationHtml(analysis) << ExclusionsHtml(analysis)
       << PlannedHtml(analysis, sensitivity)
       << "<h2>Conditions</h2>\n<table><tr><th>Condition</th><th>Block</th>"
       << "<th>n</th><th>Log-likelihood</th><th>s.e.</th><th>n</th><th>Rating</th>"
       << "<th>s.e.</th></tr>\n";
  WriteConditionsAndSurvey(html, analysis);
  WriteTests(html, analysis);
  html << "<p>Files: measures.csv (one row per participant and condition), "
       << "survey.csv, analysis.json and the figures as SVG.</p>\n</body></html>\n";
  return html.str();
}

}  // namespace scalestudy::analysis
