// Between-subject conditions end to end: bots answer the shipped fetch_between_subjects.json
// (scale vs soft choice with information gain, each with the validation block) through the
// server. Conditions alternate with registration, each participant answers only their
// condition's blocks, and the condition is in the step JSON, every export table with a
// participant, the wide table, the dashboard and the measures.
#include <gtest/gtest.h>
#include <httplib.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>

#include "admin/dashboard.h"
#include "analysis/analysis_report.h"
#include "analysis/study_analysis.h"
#include "analysis/study_measures.h"
#include "bot_played_study.h"
#include "export/table_formats.h"
#include "store/database.h"
#include "store/study_export.h"
#include "store/study_results.h"
#include "study/steps/step_type.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

TEST(BetweenSubjectsStudyTest, EachParticipantAnswersTheirConditionAndEveryTableSaysWhich) {
  const BotPlayedStudy study("fetch_between_subjects", 4, 29);
  const study::Protocol& protocol = study.protocol;
  ASSERT_EQ(protocol.conditions.size(), 2u);
  ASSERT_EQ(study.completed, 4);

  // A fifth participant, registered by hand: the step JSON says the condition (slot 4: the
  // first condition again).
  httplib::Client client(study.server->url());
  auto made =
      client.Post("/api/studies/" + protocol.study_id + "/participants", "{}", "application/json");
  ASSERT_TRUE(made);
  ASSERT_EQ(made->status, 201);
  const std::string token = json::parse(made->body)["token"];
  auto step = client.Get("/api/participants/" + token + "/step");
  ASSERT_TRUE(step);
  EXPECT_EQ(json::parse(step->body)["study"]["condition"], "scale_info");

  auto db = store::Database::Open(study.db_path).value();
  const auto participants =
      store::LoadParticipantResults(*db, protocol.study_id, study::StoredStepKinds()).value();
  ASSERT_EQ(participants.size(), 5u);
  std::map<std::int64_t, std::string> condition_of;
  std::map<std::string, int> counts;
  for (const auto& p : participants) {
    ASSERT_TRUE(p.condition.has_value());
    condition_of[p.id] = *p.condition;
    const study::Condition& condition =
        protocol.conditions[static_cast<size_t>(p.counterbalance_slot % 2)];
    EXPECT_EQ(*p.condition, condition.id) << "participant " << p.id;
    std::vector<int> sorted = p.block_order;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, condition.blocks) << "participant " << p.id;
    if (p.status == study::ParticipantStatus::kCompleted) ++counts[*p.condition];
  }
  EXPECT_EQ(counts, (std::map<std::string, int>{{"scale_info", 2}, {"soft_info", 2}}));

  // Every export table with a participant has the condition, and it is the participant's.
  std::vector<store::Table> tables =
      store::ExportAll(*db, protocol.study_id, study::StoredStepKinds()).value();
  exporting::InsertWideTable(tables, study::StoredStepKinds());
  int checked_tables = 0;
  for (const store::Table& table : tables) {
    const auto participant = std::find(table.columns.begin(), table.columns.end(), "participant");
    if (participant == table.columns.end()) continue;
    const auto condition = std::find(table.columns.begin(), table.columns.end(), "condition");
    ASSERT_NE(condition, table.columns.end()) << table.name;
    const auto p_col = participant - table.columns.begin(),
               c_col = condition - table.columns.begin();
    for (const auto& row : table.rows)
      EXPECT_EQ(std::get<std::string>(row[c_col]),
                condition_of.at(std::get<std::int64_t>(row[p_col])))
          << table.name;
    if (!table.rows.empty()) ++checked_tables;
  }
  // answers, participants, participants_wide, ratings, surveys, quiz_attempts, client_events
  // (bots send none) and attention_checks (none in this protocol): at least the first six.
  EXPECT_GE(checked_tables, 6);

  // The dashboard and the measures.
  admin::Dashboard dashboard(study.server->engine().context());
  const json list = dashboard.Participants().value();
  for (const json& p : list["participants"])
    EXPECT_EQ(p["condition"], condition_of.at(p["id"].get<std::int64_t>()));
  auto learner = study::StudyLearner::Create(protocol, SetFor(protocol)).value();
  const auto measures = analysis::MeasureStudy(*db, protocol, *learner,
                                               analysis::PosteriorSource::kStoredOrReplay, false)
                            .value();
  ASSERT_EQ(measures.size(), 4u);
  for (const auto& m : measures) {
    ASSERT_EQ(m.validation_log_likelihood.size(), 1u);
    const int block = m.validation_log_likelihood.begin()->first;
    EXPECT_EQ(protocol.blocks[static_cast<size_t>(block)].id,
              condition_of.at(m.participant_id) == "scale_info" ? "scale_information"
                                                                : "soft_information");
  }
  // Between conditions the analysis compares two groups with Welch's t-test, and says so.
  const analysis::StudyAnalysis result = analysis::Analyze(protocol, measures);
  int between = 0;
  for (const analysis::Comparison& c : result.comparisons) {
    // A survey field is compared across the conditions too (never paired fields: a participant
    // of one condition never used the other's feedback).
    if (c.measure == "survey") {
      EXPECT_NE(c.a.find("(scale_info)"), std::string::npos) << c.a;
    }
    ++between;
    EXPECT_EQ(c.design, "between") << c.measure;
    EXPECT_EQ(c.test.n_a, 2);
    EXPECT_EQ(c.test.n_b, 2);
    EXPECT_NE(c.reason.find("Welch"), std::string::npos);
    EXPECT_TRUE(std::isfinite(c.effect.g) || c.measure != "log_likelihood") << c.measure;
  }
  EXPECT_EQ(between, 4);  // log-likelihood, rating, and the two Likert fields
  const std::string report = analysis::ReportHtml(result, {});
  EXPECT_NE(report.find("Welch's t-test</td>"), std::string::npos);
}

}  // namespace
}  // namespace scalestudy::testing
