// The study-level analysis of the paper's section 6: per condition (learning block) the mean and
// standard error of the validation log-likelihood and of the Likert rating, the post-survey's
// Likert means, and t-tests between conditions with Hedges' g, as JSON and CSV tables: paired
// within participants (blocks every participant answered both of), Welch's between participants
// (blocks in different between-subject conditions of the protocol).
#ifndef SERVER_ANALYSIS_STUDY_ANALYSIS_H_
#define SERVER_ANALYSIS_STUDY_ANALYSIS_H_

#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/exclusions.h"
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

// A comparison of the protocol's plan (its "analysis" section), tested as planned: its own
// direction, then the plan's correction over all planned comparisons.
struct PlannedResult {
  study::PlannedComparison plan;
  std::optional<Comparison> comparison;  // none: fewer than 2 values (or pairs) to test
  double p_value = std::numeric_limits<double>::quiet_NaN();     // of the planned direction
  double p_adjusted = std::numeric_limits<double>::quiet_NaN();  // after the correction
  bool significant = false;                                      // p_adjusted < alpha
};

// The served protocol against a preregistration (analyze --preregistration): the same SHA-256,
// or every difference found.
struct PreregistrationCheck {
  std::string file;
  std::string sha256;  // the preregistered protocol's
  bool as_preregistered = false;
  std::vector<std::string> deviations;  // in words, each naming what differs
};

struct StudyAnalysis {
  std::string study_id, title;
  // How the features were rescaled before learning (the protocol's trajectories.normalize).
  learner::FeatureScaling feature_normalization = learner::FeatureScaling::kNone;
  std::vector<ParticipantMeasures> participants;  // those analysed
  std::vector<ConditionSummary> conditions;
  std::vector<SurveySummary> survey;
  std::vector<Comparison> comparisons;  // every pair: exploratory when the protocol has a plan
  std::optional<study::AnalysisPlan> plan;
  std::vector<PlannedResult> planned;  // in the plan's order
  // Who the exclusion rules left out (not in `participants`), and the participants before them.
  std::vector<Exclusion> excluded;
  int participants_before_exclusions = 0;
  std::optional<PreregistrationCheck> preregistration;
  // The protocol versions whose participants were analysed, and, when versions whose learning or
  // validation differ were pooled (analyze --pool-versions), where they differ.
  std::vector<int> protocol_versions = {1};
  std::optional<std::string> pooled_difference;
};

// Summaries and tests over `participants` (typically the completed ones, not excluded). Every
// pair of conditions is compared on log-likelihood and rating; survey fields within the same
// group when every participant answered every block, and each survey field between every two
// between-subject conditions when the protocol has them; and the protocol's planned comparisons.
StudyAnalysis Analyze(const study::Protocol& protocol,
                      std::vector<ParticipantMeasures> participants);

// What experimenters are shown (the dashboard, `scalestudy analyze`): Analyze over the
// participants that `rules` leave (every one when null), with who was excluded and how many there
// were before, the protocol versions pooled (sorted) and where they differ, if they do.
StudyAnalysis AnalyzeAfterExclusions(const study::Protocol& protocol,
                                     std::vector<ParticipantMeasures> measured,
                                     const study::ExclusionRules* rules, std::vector<int> versions,
                                     std::optional<std::string> pooled_difference);

nlohmann::json AnalysisJson(const StudyAnalysis& analysis);

// One row per participant and condition: participant, label, status, block id, condition,
// feedback, algorithm, validation_log_likelihood, rating (empty where not defined).
store::Table MeasuresTable(const StudyAnalysis& analysis);
// One row per participant: the post-survey's Likert answers, a column per field.
store::Table SurveyTable(const StudyAnalysis& analysis, const study::Protocol& protocol);

}  // namespace scalestudy::analysis

#endif  // SERVER_ANALYSIS_STUDY_ANALYSIS_H_
