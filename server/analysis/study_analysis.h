// The study-level analysis of the paper's section 6: per condition (learning block) the mean and
// standard error of the validation log-likelihood and of the Likert rating, the post-survey's
// Likert means, and t-tests between conditions with Hedges' g, as JSON and CSV tables: paired
// within participants (blocks every participant answered both of), Welch's between participants
// (blocks in different between-subject conditions of the protocol).
#ifndef SERVER_ANALYSIS_STUDY_ANALYSIS_H_
#define SERVER_ANALYSIS_STUDY_ANALYSIS_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/statistics.h"
#include "analysis/study_measures.h"
#include "learner/feature_scaling.h"
#include "store/study_export.h"
#include "study/protocol.h"

namespace scalestudy::analysis {

struct ConditionSummary {
  Condition condition;
  MeanAndError log_likelihood;
  MeanAndError rating;
};

struct SurveySummary {
  std::string field;  // the post-survey field id, e.g. easiness_scale
  std::string label;  // its question
  std::string group;  // the field id up to its first '_' (e.g. easiness): fields compared
  MeanAndError value;
};

// The t-test of one comparison: paired (n_a = n_b = the pairs) or Welch's (the two groups).
struct TTest {
  int n_a = 0, n_b = 0;
  double mean_difference = 0.0;  // mean(A - B) paired, mean(A) - mean(B) between
  double t = 0.0;
  double degrees_of_freedom = 0.0;
  double p_value = 1.0;
};

// Measure `measure` compared between `a` and `b` (condition labels or survey fields): within
// participants, a paired t-test over those who have both; between participants (the protocol's
// between-subject conditions never put both blocks in one), Welch's t-test.
struct Comparison {
  std::string measure;  // log_likelihood, rating or survey
  std::string a, b;
  std::string design;  // "within" (paired t-test) or "between" (Welch's t-test)
  std::string reason;  // why this test, in words for the report
  TTest test;
  EffectSize effect;  // Hedges' g (paired: g_z) with its 95 % interval
};

struct StudyAnalysis {
  std::string study_id, title;
  // How the features were rescaled before learning (the protocol's trajectories.normalize).
  learner::FeatureScaling feature_normalization = learner::FeatureScaling::kNone;
  std::vector<ParticipantMeasures> participants;  // those analysed
  std::vector<ConditionSummary> conditions;
  std::vector<SurveySummary> survey;
  std::vector<Comparison> comparisons;
  // The protocol versions whose participants were analysed, and, when versions whose learning or
  // validation differ were pooled (analyze --pool-versions), where they differ.
  std::vector<int> protocol_versions = {1};
  std::optional<std::string> pooled_difference;
};

// Summaries and tests over `participants` (typically the completed ones). Every pair of
// conditions is compared on log-likelihood and rating; survey fields within the same group.
StudyAnalysis Analyze(const study::Protocol& protocol,
                      std::vector<ParticipantMeasures> participants);

nlohmann::json AnalysisJson(const StudyAnalysis& analysis);

// One row per participant and condition: participant, label, status, block id, condition,
// feedback, algorithm, validation_log_likelihood, rating (empty where not defined).
store::Table MeasuresTable(const StudyAnalysis& analysis);
// One row per participant: the post-survey's Likert answers, a column per field.
store::Table SurveyTable(const StudyAnalysis& analysis, const study::Protocol& protocol);

}  // namespace scalestudy::analysis

#endif  // SERVER_ANALYSIS_STUDY_ANALYSIS_H_
