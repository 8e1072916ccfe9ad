// A study that learns sigma online, end to end: bots answer the demo protocol (with "sigma":
// {"learn": true, ...}) through the server; every posterior snapshot, the final samples, the
// learning answers, the answers export, the dashboard and the analysis carry sigma, and
// replaying the stored answers gives the stored posterior again.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "admin/dashboard.h"
#include "bot_played_study.h"
#include "store/database.h"
#include "store/study_export.h"
#include "study/steps/query_tables.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

TEST(LearnedSigmaStudyTest, BotsDashboardExportAndAnalysisCarrySigma) {
  const BotPlayedStudy study("demo_driver", 4, 17, [](json& text) {
    text["model"]["sigma"] = {{"learn", true},
                              {"prior", {{"kind", "log_uniform"}, {"min", 0.05}, {"max", 1.0}}}};
  });
  const study::Protocol& protocol = study.protocol;
  ASSERT_TRUE(protocol.model.learned_sigma.has_value());
  ASSERT_EQ(study.completed, 4);

  auto db = store::Database::Open(study.db_path).value();
  // Every snapshot has sigma's mean and spread inside the prior; the final samples carry sigma.
  auto snapshots = db->Query(
                         "SELECT mean_sigma, sd_sigma, samples_json, answer_count, "
                         "participant_id, block_position FROM posterior_snapshots")
                       .value();
  int rows = 0, with_samples = 0;
  while (snapshots.Step().value()) {
    ++rows;
    ASSERT_FALSE(snapshots.ColumnIsNull(0));
    const double mean = snapshots.ColumnDouble(0), sd = snapshots.ColumnDouble(1);
    EXPECT_GE(mean, 0.05);
    EXPECT_LE(mean, 1.0);
    EXPECT_GT(sd, 0.0);
    if (snapshots.ColumnIsNull(2)) continue;
    ++with_samples;
    const json samples = json::parse(snapshots.ColumnText(2));
    ASSERT_TRUE(samples.contains("sigma"));
    ASSERT_EQ(samples["sigma"].size(), samples["w"].size());
    double sum = 0.0;
    for (const json& s : samples["sigma"]) sum += s.get<double>();
    EXPECT_NEAR(sum / static_cast<double>(samples["sigma"].size()), mean, 1e-9);
  }
  EXPECT_EQ(rows, 4 * 2 * 5);  // 4 participants x 2 learning blocks x 5 answers
  EXPECT_EQ(with_samples, 4 * 2);

  // The answers export: posterior_mean_sigma on learning answers, empty on validation ones.
  const store::Table answers =
      store::ExportStepTable(*db, study::AnswersTable(), protocol.study_id).value();
  const auto column =
      std::find(answers.columns.begin(), answers.columns.end(), "posterior_mean_sigma") -
      answers.columns.begin();
  const auto role =
      std::find(answers.columns.begin(), answers.columns.end(), "role") - answers.columns.begin();
  ASSERT_LT(column, static_cast<long>(answers.columns.size()));
  int learning = 0;
  for (const auto& row : answers.rows) {
    const bool is_learning = std::get<std::string>(row[role]) == "learning";
    learning += is_learning;
    EXPECT_EQ(std::holds_alternative<double>(row[column]), is_learning);
  }
  EXPECT_EQ(learning, 40);

  // The dashboard's participant detail: E[sigma] and its s.d. after each answer.
  admin::Dashboard dashboard(study.server->engine().context());
  const json participants = dashboard.Participants().value();
  const std::int64_t first = participants["participants"][0]["id"].get<std::int64_t>();
  const json detail = dashboard.Participant(first).value();
  ASSERT_EQ(detail["learning_blocks"].size(), 2u);
  for (const json& block : detail["learning_blocks"]) {
    ASSERT_EQ(block["history"].size(), 5u);
    for (const json& h : block["history"]) {
      EXPECT_TRUE(h["mean_sigma"].is_number());
      EXPECT_GT(h["sd_sigma"].get<double>(), 0.0);
    }
  }

  // The analysis: the stored posteriors and replayed ones agree, sigma included, for both
  // learning blocks of the 4 participants.
  EXPECT_EQ(ExpectStoredPosteriorsReplay(*db, protocol), 4 * 2);
}

}  // namespace
}  // namespace scalestudy::testing
