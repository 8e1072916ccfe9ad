// The study-level analysis of the paper's section 6: per condition (learning block) the mean and
// standard error of the validation log-likelihood and of the Likert rating, the post-survey's
// Likert means, and paired-sample t-tests between conditions, as JSON and CSV tables.
#ifndef SERVER_ANALYSIS_STUDY_ANALYSIS_H_
#define SERVER_ANALYSIS_STUDY_ANALYSIS_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/statistics.h"
#include "analysis/study_measures.h"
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

// A paired t-test of measure `measure` between `a` and `b` (condition labels or survey fields),
// over the participants who have both.
struct Comparison {
  std::string measure;  // log_likelihood, rating or survey
  std::string a, b;
  PairedTTestResult test;
};

struct StudyAnalysis {
  std::string study_id, title;
  std::vector<ParticipantMeasures> participants;  // those analysed
  std::vector<ConditionSummary> conditions;
  std::vector<SurveySummary> survey;
  std::vector<Comparison> comparisons;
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
