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

}  // namespace

StudyAnalysis Analyze(const study::Protocol& protocol,
                      std::vector<ParticipantMeasures> participants) {
  StudyAnalysis out{protocol.study_id,
                    protocol.title,
                    protocol.trajectories.normalize,
                    std::move(participants),
                    {},
                    {},
                    {},
                    {1},
                    std::nullopt};
  const auto& ps = out.participants;
  const std::vector<Condition> conditions = LearningConditions(protocol);
  auto ll_of = [](int block) {
    return [block](const ParticipantMeasures& p) {
      return Lookup(p.validation_log_likelihood, block);
    };
  };
  auto rating_of = [](int block) {
    return [block](const ParticipantMeasures& p) { return Lookup(p.rating, block); };
  };
  auto survey_of = [](std::string field) {
    return [field](const ParticipantMeasures& p) { return Lookup(p.survey, field); };
  };
  for (const auto& c : conditions)
    out.conditions.push_back({c, Summarize(Values(ps, ll_of(c.block_index))),
                              Summarize(Values(ps, rating_of(c.block_index)))});
  for (size_t i = 0; i < conditions.size(); ++i) {
    for (size_t j = i + 1; j < conditions.size(); ++j) {
      const Condition &a = conditions[i], &b = conditions[j];
      const auto compare = Within(protocol, a.block_index, b.block_index)
                               ? Compare<decltype(ll_of(0))>
                               : CompareBetween<decltype(ll_of(0))>;
      if (auto c = compare(ps, "log_likelihood", a.label, b.label, ll_of(a.block_index),
                           ll_of(b.block_index)))
        out.comparisons.push_back(*c);
      const auto compare_rating = Within(protocol, a.block_index, b.block_index)
                                      ? Compare<decltype(rating_of(0))>
                                      : CompareBetween<decltype(rating_of(0))>;
      if (auto c = compare_rating(ps, "rating", a.label, b.label, rating_of(a.block_index),
                                  rating_of(b.block_index)))
        out.comparisons.push_back(*c);
    }
  }
  for (const auto& field : protocol.post_survey) {
    if (field.type != study::FormFieldType::kLikert) continue;
    out.survey.push_back(
        {field.id, field.label, GroupOf(field.id), Summarize(Values(ps, survey_of(field.id)))});
  }
  for (size_t i = 0; i < out.survey.size(); ++i) {
    for (size_t j = i + 1; j < out.survey.size(); ++j) {
      const SurveySummary &a = out.survey[i], &b = out.survey[j];
      if (a.group != b.group) continue;
      if (auto c = Compare(ps, "survey", a.field, b.field, survey_of(a.field), survey_of(b.field)))
        out.comparisons.push_back(*c);
    }
  }
  return out;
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
  for (const auto& c : analysis.comparisons)
    comparisons.push_back(
        {{"measure", c.measure},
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
           {"ci95", {NumberOrNull(c.effect.low), NumberOrNull(c.effect.high)}}}}});
  return {{"study", analysis.study_id},
          {"title", analysis.title},
          {"feature_normalization", learner::ToString(analysis.feature_normalization)},
          {"participants", analysis.participants.size()},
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
