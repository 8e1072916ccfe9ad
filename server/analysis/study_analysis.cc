#include "analysis/study_analysis.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace scalestudy::analysis {
namespace {

using nlohmann::json;

json NumberOrNull(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

json SummaryJson(const MeanAndError& s) {
  return {{"n", s.n}, {"mean", NumberOrNull(s.mean)}, {"se", NumberOrNull(s.standard_error)}};
}

// The values of `get` over the participants, and the pairs of two such measures.
template <typename Get>
std::vector<double> Values(const std::vector<ParticipantMeasures>& participants, Get get) {
  std::vector<double> values;
  for (const auto& p : participants)
    if (std::optional<double> v = get(p)) values.push_back(*v);
  return values;
}

// Within participants: a paired t-test over those who have both measures.
template <typename Get>
std::optional<Comparison> Compare(const std::vector<ParticipantMeasures>& participants,
                                  const std::string& measure, const std::string& a_name,
                                  const std::string& b_name, Get get_a, Get get_b) {
  std::vector<double> a, b;
  for (const auto& p : participants) {
    const std::optional<double> x = get_a(p), y = get_b(p);
    if (!x || !y) continue;
    a.push_back(*x);
    b.push_back(*y);
  }
  auto test = PairedTTest(a, b);
  if (!test) return std::nullopt;
  return Comparison{measure,
                    a_name,
                    b_name,
                    "within",
                    "the same " + std::to_string(test->n) + " participants answered both: pairs",
                    {test->n, test->n, test->mean_difference, test->t,
                     static_cast<double>(test->degrees_of_freedom), test->p_value},
                    HedgesGPaired(a, b)};
}

// Between participants: Welch's t-test of the participants who have a against those who have b.
template <typename Get>
std::optional<Comparison> CompareBetween(const std::vector<ParticipantMeasures>& participants,
                                         const std::string& measure, const std::string& a_name,
                                         const std::string& b_name, Get get_a, Get get_b) {
  const std::vector<double> a = Values(participants, get_a), b = Values(participants, get_b);
  auto test = WelchTTest(a, b);
  if (!test) return std::nullopt;
  return Comparison{measure,
                    a_name,
                    b_name,
                    "between",
                    "different between-subject conditions: two independent groups, whose "
                    "variances may differ (Welch)",
                    {test->n_a, test->n_b, test->mean_difference, test->t, test->degrees_of_freedom,
                     test->p_value},
                    HedgesGIndependent(a, b)};
}

// Whether some participant may answer both blocks: always without conditions, else when one
// condition has both.
bool Within(const study::Protocol& protocol, int a, int b) {
  if (protocol.conditions.empty()) return true;
  for (const study::Condition& c : protocol.conditions) {
    const bool has_a = std::find(c.blocks.begin(), c.blocks.end(), a) != c.blocks.end();
    const bool has_b = std::find(c.blocks.begin(), c.blocks.end(), b) != c.blocks.end();
    if (has_a && has_b) return true;
  }
  return false;
}

std::string GroupOf(const std::string& field) { return field.substr(0, field.find('_')); }

// The cell of a value that may be missing (NULL).
template <typename T>
store::Cell CellOf(const std::optional<T>& value) {
  store::Cell cell;
  if (value) cell = *value;
  return cell;
}

template <typename Map, typename Key>
std::optional<double> Lookup(const Map& map, const Key& key) {
  auto it = map.find(key);
  if (it == map.end()) return std::nullopt;
  return static_cast<double>(it->second);
}

json ComparisonJson(const Comparison& c) {
  return {{"measure", c.measure},
          {"a", c.a},
          {"b", c.b},
          {"design", c.design},
          {"test", c.design == "within" ? "paired t-test" : "Welch's t-test"},
          {"reason", c.reason},
          {"n", c.design == "within" ? c.test.n_a : c.test.n_a + c.test.n_b},
          {"n_a", c.test.n_a},
          {"n_b", c.test.n_b},
          {"mean_difference", NumberOrNull(c.test.mean_difference)},
          {"t", std::isfinite(c.test.t) ? json(c.test.t) : json(nullptr)},
          {"df", NumberOrNull(c.test.degrees_of_freedom)},
          {"p", NumberOrNull(c.test.p_value)},
          {"hedges_g",
           {{"g", NumberOrNull(c.effect.g)},
            {"ci95", {NumberOrNull(c.effect.low), NumberOrNull(c.effect.high)}}}}};
}

}  // namespace

namespace {

auto LogLikelihoodOf(int block) {
  return
      [block](const ParticipantMeasures& p) { return Lookup(p.validation_log_likelihood, block); };
}
auto RatingOf(int block) {
  return [block](const ParticipantMeasures& p) { return Lookup(p.rating, block); };
}
auto SurveyOf(std::string field) {
  return [field](const ParticipantMeasures& p) { return Lookup(p.survey, field); };
}
// A survey field's answers of one between-subject condition's participants.
auto SurveyInCondition(std::string field, std::string condition) {
  return [field, condition](const ParticipantMeasures& p) -> std::optional<double> {
    if (p.condition != condition) return std::nullopt;
    return Lookup(p.survey, field);
  };
}

// Learning blocks `a` and `b` compared on `measure` (log_likelihood or rating): paired when some
// participant may answer both, else Welch's.
std::optional<Comparison> CompareBlocks(const study::Protocol& protocol,
                                        const std::vector<ParticipantMeasures>& ps,
                                        const std::string& measure, const Condition& a,
                                        const Condition& b) {
  const bool within = Within(protocol, a.block_index, b.block_index);
  if (measure == "log_likelihood") {
    const auto get_a = LogLikelihoodOf(a.block_index), get_b = LogLikelihoodOf(b.block_index);
    return within ? Compare(ps, measure, a.label, b.label, get_a, get_b)
                  : CompareBetween(ps, measure, a.label, b.label, get_a, get_b);
  }
  const auto get_a = RatingOf(a.block_index), get_b = RatingOf(b.block_index);
  return within ? Compare(ps, measure, a.label, b.label, get_a, get_b)
                : CompareBetween(ps, measure, a.label, b.label, get_a, get_b);
}

// Survey field `field` between conditions `a` and `b` (Welch's); the names are "field (a)".
std::optional<Comparison> CompareSurveyAcross(const std::vector<ParticipantMeasures>& ps,
                                              const std::string& field, const std::string& a,
                                              const std::string& b) {
  auto c = CompareBetween(ps, "survey", field + " (" + a + ")", field + " (" + b + ")",
                          SurveyInCondition(field, a), SurveyInCondition(field, b));
  if (c)
    c->reason =
        "one survey field answered in different between-subject conditions: two "
        "independent groups, whose variances may differ (Welch)";
  return c;
}

const Condition* FindCondition(const std::vector<Condition>& conditions, const std::string& id) {
  for (const Condition& c : conditions)
    if (c.block_id == id) return &c;
  return nullptr;
}

// One planned comparison tested in its direction (the adjustment comes after all of them).
PlannedResult TestPlanned(const study::Protocol& protocol, const std::vector<Condition>& conditions,
                          const std::vector<ParticipantMeasures>& ps,
                          const study::PlannedComparison& plan) {
  PlannedResult out{plan, std::nullopt};
  if (plan.measure != study::PlannedMeasure::kSurvey) {
    const Condition *a = FindCondition(conditions, plan.a), *b = FindCondition(conditions, plan.b);
    if (a && b)
      out.comparison =
          CompareBlocks(protocol, ps, std::string(study::ToString(plan.measure)), *a, *b);
  } else if (plan.field.empty()) {
    out.comparison = Compare(ps, "survey", plan.a, plan.b, SurveyOf(plan.a), SurveyOf(plan.b));
  } else {
    out.comparison = CompareSurveyAcross(ps, plan.field, plan.a, plan.b);
  }
  if (!out.comparison) return out;
  const TTest& t = out.comparison->test;
  out.p_value =
      plan.sided == study::Sidedness::kTwoSided
          ? t.p_value
          : OneSidedPValue(t.t, t.degrees_of_freedom, plan.sided == study::Sidedness::kGreater);
  return out;
}

// The plan's comparisons, tested and adjusted by its correction.
std::vector<PlannedResult> TestPlan(const study::Protocol& protocol,
                                    const std::vector<Condition>& conditions,
                                    const std::vector<ParticipantMeasures>& ps,
                                    const study::AnalysisPlan& plan) {
  std::vector<PlannedResult> out;
  std::vector<double> p;
  for (const auto& planned : plan.comparisons) {
    out.push_back(TestPlanned(protocol, conditions, ps, planned));
    p.push_back(out.back().p_value);
  }
  const std::vector<double> adjusted = plan.correction == study::Correction::kHolm ? HolmAdjusted(p)
                                       : plan.correction == study::Correction::kBonferroni
                                           ? BonferroniAdjusted(p)
                                           : p;
  for (size_t i = 0; i < out.size(); ++i) {
    out[i].p_adjusted = adjusted[i];
    out[i].significant = adjusted[i] < plan.alpha;  // false for NaN
  }
  return out;
}

// The survey's exploratory comparisons: fields of one group, paired, when every participant
// answered every block (a between-subject participant rates a feedback type they never used);
// and each field between every two conditions.
void CompareSurvey(const study::Protocol& protocol, StudyAnalysis& out) {
  const auto& ps = out.participants;
  if (protocol.conditions.empty()) {
    for (size_t i = 0; i < out.survey.size(); ++i) {
      for (size_t j = i + 1; j < out.survey.size(); ++j) {
        const SurveySummary &a = out.survey[i], &b = out.survey[j];
        if (a.group != b.group) continue;
        if (auto c = Compare(ps, "survey", a.field, b.field, SurveyOf(a.field), SurveyOf(b.field)))
          out.comparisons.push_back(*c);
      }
    }
    return;
  }
  for (const SurveySummary& s : out.survey)
    for (size_t i = 0; i < protocol.conditions.size(); ++i)
      for (size_t j = i + 1; j < protocol.conditions.size(); ++j)
        if (auto c = CompareSurveyAcross(ps, s.field, protocol.conditions[i].id,
                                         protocol.conditions[j].id))
          out.comparisons.push_back(*c);
}

}  // namespace

StudyAnalysis Analyze(const study::Protocol& protocol,
                      std::vector<ParticipantMeasures> participants) {
  StudyAnalysis out;
  out.study_id = protocol.study_id;
  out.title = protocol.title;
  out.feature_normalization = protocol.trajectories.normalize;
  out.participants = std::move(participants);
  out.participants_before_exclusions = static_cast<int>(out.participants.size());
  out.plan = protocol.analysis;
  const auto& ps = out.participants;
  const std::vector<Condition> conditions = LearningConditions(protocol);
  for (const auto& c : conditions)
    out.conditions.push_back({c, Summarize(Values(ps, LogLikelihoodOf(c.block_index))),
                              Summarize(Values(ps, RatingOf(c.block_index)))});
  for (size_t i = 0; i < conditions.size(); ++i) {
    for (size_t j = i + 1; j < conditions.size(); ++j) {
      for (const char* measure : {"log_likelihood", "rating"})
        if (auto c = CompareBlocks(protocol, ps, measure, conditions[i], conditions[j]))
          out.comparisons.push_back(*c);
    }
  }
  for (const auto& field : protocol.post_survey) {
    if (field.type != study::FormFieldType::kLikert) continue;
    out.survey.push_back(
        {field.id, field.label, GroupOf(field.id), Summarize(Values(ps, SurveyOf(field.id)))});
  }
  CompareSurvey(protocol, out);
  if (protocol.analysis) out.planned = TestPlan(protocol, conditions, ps, *protocol.analysis);
  return out;
}

StudyAnalysis AnalyzeAfterExclusions(const study::Protocol& protocol,
                                     std::vector<ParticipantMeasures> measured,
                                     const study::ExclusionRules* rules, std::vector<int> versions,
                                     std::optional<std::string> pooled_difference) {
  std::vector<Exclusion> excluded;
  const int before = static_cast<int>(measured.size());
  if (rules) {
    excluded = FindExclusions(*rules, measured);
    measured = WithoutExcluded(std::move(measured), excluded);
  }
  StudyAnalysis result = Analyze(protocol, std::move(measured));
  result.excluded = std::move(excluded);
  result.participants_before_exclusions = before;
  std::sort(versions.begin(), versions.end());
  result.protocol_versions = std::move(versions);
  result.pooled_difference = std::move(pooled_difference);
  return result;
}

json AnalysisJson(const StudyAnalysis& analysis) {
  json conditions = json::array(), survey = json::array(), comparisons = json::array();
  for (const auto& c : analysis.conditions)
    conditions.push_back({{"block_index", c.condition.block_index},
                          {"block_id", c.condition.block_id},
                          {"label", c.condition.label},
                          {"feedback", c.condition.feedback},
                          {"algorithm", c.condition.algorithm},
                          {"validation_log_likelihood", SummaryJson(c.log_likelihood)},
                          {"rating", SummaryJson(c.rating)}});
  for (const auto& s : analysis.survey)
    survey.push_back({{"field", s.field},
                      {"label", s.label},
                      {"group", s.group},
                      {"value", SummaryJson(s.value)}});
  for (const auto& c : analysis.comparisons) comparisons.push_back(ComparisonJson(c));
  json planned = json::array(), excluded = json::array();
  for (const auto& r : analysis.planned)
    planned.push_back({{"id", r.plan.id},
                       {"hypothesis", r.plan.hypothesis},
                       {"measure", std::string(study::ToString(r.plan.measure))},
                       {"a", r.plan.a},
                       {"b", r.plan.b},
                       {"field", r.plan.field.empty() ? json(nullptr) : json(r.plan.field)},
                       {"sided", std::string(study::ToString(r.plan.sided))},
                       {"result", r.comparison ? ComparisonJson(*r.comparison) : json(nullptr)},
                       {"p", NumberOrNull(r.p_value)},
                       {"p_adjusted", NumberOrNull(r.p_adjusted)},
                       {"significant", r.significant}});
  for (const auto& e : analysis.excluded)
    excluded.push_back({{"participant_id", e.participant_id},
                        {"label", e.label ? json(*e.label) : json(nullptr)},
                        {"prolific_pid", e.prolific_pid ? json(*e.prolific_pid) : json(nullptr)},
                        {"reasons", e.reasons}});
  json preregistration = nullptr;
  if (analysis.preregistration)
    preregistration = {{"file", analysis.preregistration->file},
                       {"sha256", analysis.preregistration->sha256},
                       {"as_preregistered", analysis.preregistration->as_preregistered},
                       {"deviations", analysis.preregistration->deviations}};
  json plan = nullptr;
  if (analysis.plan)
    plan = {{"alpha", analysis.plan->alpha},
            {"correction", std::string(study::ToString(analysis.plan->correction))}};
  return {{"study", analysis.study_id},
          {"title", analysis.title},
          {"feature_normalization", learner::ToString(analysis.feature_normalization)},
          {"participants", analysis.participants.size()},
          {"participants_before_exclusions", analysis.participants_before_exclusions},
          {"excluded", excluded},
          {"plan", plan},
          {"preregistration", preregistration},
          {"planned", planned},
          {"protocol_versions", analysis.protocol_versions},
          {"pooled_difference",
           analysis.pooled_difference ? json(*analysis.pooled_difference) : json(nullptr)},
          {"conditions", conditions},
          {"survey", survey},
          {"comparisons", comparisons}};
}

store::Table MeasuresTable(const StudyAnalysis& analysis) {
  store::Table table{"measures",
                     {"participant_id", "label", "status", "block_id", "condition", "feedback",
                      "algorithm", "validation_log_likelihood", "rating", "protocol_version"},
                     {}};
  for (const auto& p : analysis.participants) {
    for (const auto& c : analysis.conditions) {
      const int block = c.condition.block_index;
      std::optional<std::int64_t> rating;
      if (auto r = Lookup(p.rating, block)) rating = static_cast<std::int64_t>(*r);
      table.rows.push_back({p.participant_id, CellOf(p.label), p.status, c.condition.block_id,
                            c.condition.label, c.condition.feedback, c.condition.algorithm,
                            CellOf(Lookup(p.validation_log_likelihood, block)), CellOf(rating),
                            std::int64_t{p.protocol_version}});
    }
  }
  return table;
}

store::Table SurveyTable(const StudyAnalysis& analysis, const study::Protocol& protocol) {
  store::Table table{"survey", {"participant_id", "label", "status"}, {}};
  const std::vector<std::string> fields = SurveyLikertFields(protocol);
  for (const auto& f : fields) table.columns.push_back(f);
  table.columns.push_back("protocol_version");
  for (const auto& p : analysis.participants) {
    std::vector<store::Cell> row = {p.participant_id, CellOf(p.label), p.status};
    for (const auto& f : fields) row.push_back(CellOf(Lookup(p.survey, f)));
    row.push_back(std::int64_t{p.protocol_version});
    table.rows.push_back(std::move(row));
  }
  return table;
}

}  // namespace scalestudy::analysis
