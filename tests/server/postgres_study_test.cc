// The study on the PostgreSQL store, end to end in one process: a seeded bot run exports the same
// tables, cell for cell, as the same run on SQLite (the times aside), and analyses the same; the
// dashboard reads it; `scalestudy copy-db` moves a SQLite study there (and into a database that
// holds another study), where its participants' links keep working.
#include <gtest/gtest.h>

#include "admin/dashboard.h"
#include "analysis/study_analysis.h"
#include "analysis/study_measures.h"
#include "bot/study_bot.h"
#include "cli/commands.h"
#include "store/study_copy.h"
#include "store/study_export.h"
#include "study/admin_auth.h"
#include "study/steps/step_type.h"
#include "study/study_learner.h"
#include "test_databases.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

// Columns whose values are times of the run (they differ between two runs, not between stores).
bool IsTimeOfTheRun(const std::string& column) {
  return column.ends_with("_at") || column == "server_ms" || column == "seconds_to_complete" ||
         column == "block_seconds" || column == "client_time" || column == "client_time_ms";
}

class PostgresStudyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (SkipWithoutPostgres()) GTEST_SKIP() << "no PostgreSQL server for tests";
    protocol_ = WithLightSampler(ShippedProtocol("demo_driver"));
    protocol_.seed = 31;
  }

  // Three bots (one at a time: the same registration order) through a server on `target`.
  std::vector<bot::BotRun> PlayBots(const std::string& target, const std::string& dir,
                                    study::AdminAuth* admin = nullptr) {
    TestServer server(protocol_, target, dir, {.admin = admin});
    bot::BotOptions options{server.url(), protocol_.study_id, 3, 1, 9};
    const bot::BotReport report = bot::RunBots(options, SetFor(protocol_));
    EXPECT_EQ(report.completed, 3) << bot::FormatReport(report);
    return report.runs;
  }

  study::Protocol protocol_;
};

TEST_F(PostgresStudyTest, ASeededBotRunExportsAndAnalysesTheSameOnBothBackends) {
  TestDatabase sqlite(Backend::kSqlite, "same_run"), postgres(Backend::kPostgres, "same_run");
  const auto runs_sqlite = PlayBots(sqlite.target(), sqlite.folder());
  const auto runs_postgres = PlayBots(postgres.target(), sqlite.folder());
  for (size_t i = 0; i < runs_sqlite.size(); ++i)
    EXPECT_EQ(runs_sqlite[i].queries, runs_postgres[i].queries) << "participant " << i;

  auto a = store::Database::Open(sqlite.target()).value();
  auto b = store::Database::Open(postgres.target()).value();
  const auto tables_a = store::ExportAll(*a, protocol_.study_id, study::StoredStepKinds()).value();
  const auto tables_b = store::ExportAll(*b, protocol_.study_id, study::StoredStepKinds()).value();
  ASSERT_EQ(tables_a.size(), tables_b.size());
  int compared = 0;
  for (size_t t = 0; t < tables_a.size(); ++t) {
    const store::Table &x = tables_a[t], &y = tables_b[t];
    ASSERT_EQ(x.name, y.name);
    ASSERT_EQ(x.columns, y.columns) << x.name;
    ASSERT_EQ(x.rows.size(), y.rows.size()) << x.name;
    for (size_t r = 0; r < x.rows.size(); ++r)
      for (size_t c = 0; c < x.columns.size(); ++c) {
        if (IsTimeOfTheRun(x.columns[c])) {
          // Present in both or in neither, and of the same type.
          EXPECT_EQ(x.rows[r][c].index(), y.rows[r][c].index()) << x.name << "." << x.columns[c];
          continue;
        }
        EXPECT_EQ(x.rows[r][c], y.rows[r][c])
            << x.name << " row " << r << " column " << x.columns[c];
        ++compared;
      }
  }
  EXPECT_GT(compared, 1500);  // every table, every column but the times

  // The analysis reads both stores to the same result.
  auto learner = study::StudyLearner::Create(protocol_, SetFor(protocol_)).value();
  auto analysed = [&](store::Database& db) {
    auto measures = analysis::MeasureStudy(db, protocol_, *learner,
                                           analysis::PosteriorSource::kStoredOrReplay, false)
                        .value();
    return analysis::AnalysisJson(analysis::Analyze(protocol_, std::move(measures)));
  };
  const json from_sqlite = analysed(*a), from_postgres = analysed(*b);
  EXPECT_EQ(from_sqlite, from_postgres);
  EXPECT_EQ(from_postgres["participants"], 3);
}

// The experimenters' pages on a PostgreSQL study: the dashboard's reads, a participant's
// detail, the summary, the downloads, open and close.
TEST_F(PostgresStudyTest, TheDashboardAndTheDownloadsReadAPostgresStudy) {
  TestDatabase postgres(Backend::kPostgres, "dashboard");
  const std::string token = "postgres-dashboard-token-0123456789";
  // The schema first (the engine migrates it), then the admin credential on it.
  { TestServer migrate(protocol_, postgres.target(), postgres.folder()); }
  auto admin = study::AdminAuth::Open(postgres.target(), token, nullptr).value();
  TestServer server(protocol_, postgres.target(), postgres.folder(), {.admin = admin.get()});
  bot::BotOptions options{server.url(), protocol_.study_id, 2, 2, 5};
  ASSERT_EQ(bot::RunBots(options, SetFor(protocol_)).completed, 2);
  httplib::Client api(server.url());
  const httplib::Headers auth = {{"Authorization", "Bearer " + token}};
  for (const std::string path :
       {"/api/admin/studies/demo_driver", "/api/admin/studies/demo_driver/participants",
        "/api/admin/studies/demo_driver/participants/1", "/api/admin/studies/demo_driver/summary",
        "/api/admin/studies/demo_driver/export.json",
        "/api/admin/studies/demo_driver/export/participants_wide.csv"}) {
    auto r = api.Get(path, auth);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 200) << path << ": " << r->body;
  }
  const json participants =
      json::parse(api.Get("/api/admin/studies/demo_driver/participants", auth)->body);
  EXPECT_NE(participants.dump().find("completed"), std::string::npos);
  ASSERT_EQ(api.Post("/api/admin/studies/demo_driver/close", auth, "", "text/plain")->status, 200);
  EXPECT_EQ(api.Post("/api/studies/demo_driver/participants", "{}", "application/json")->status,
            403);
  ASSERT_EQ(api.Post("/api/admin/studies/demo_driver/open", auth, "", "text/plain")->status, 200);
  EXPECT_EQ(api.Post("/api/studies/demo_driver/participants", "{}", "application/json")->status,
            201);
}

// copy-db from SQLite to PostgreSQL: equal exports (it checks them before committing), a second
// copy refused, and the participants' links working on a server of the new store with the old
// secret.
TEST_F(PostgresStudyTest, CopyDbMovesASqliteStudyWhereItsLinksKeepWorking) {
  TestDatabase sqlite(Backend::kSqlite, "copy_from"), postgres(Backend::kPostgres, "copy_to");
  const auto runs = PlayBots(sqlite.target(), sqlite.folder());
  ASSERT_EQ(CopyDbCommand({"--from", sqlite.target(), "--to", postgres.target()}), 0);
  EXPECT_EQ(CopyDbCommand({"--from", sqlite.target(), "--to", postgres.target()}), 1)
      << "the target holds the study already";
  EXPECT_EQ(CopyDbCommand({"--from", sqlite.target()}), 2);
  TestServer server(protocol_, postgres.target(), sqlite.folder());
  httplib::Client api(server.url());
  for (const auto& run : runs) {
    auto r = api.Get("/api/participants/" + run.token + "/step");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(json::parse(r->body)["kind"], "complete");
  }
  // The copied study goes on: the next registration takes the next slot.
  bot::BotOptions more{server.url(), protocol_.study_id, 1, 1, 10};
  const auto report = bot::RunBots(more, SetFor(protocol_));
  ASSERT_EQ(report.completed, 1);
  auto db = store::Database::Open(postgres.target()).value();
  auto slot = db->Prepare("SELECT MAX(counterbalance_slot) FROM participants").value();
  ASSERT_TRUE(slot.Step().value());
  EXPECT_EQ(slot.ColumnInt(0), 3);
}

// Into a database that holds another study: the copy's participants are numbered after the
// other study's, and its export equals the source's with the ids mapped (CopyStudy checks it).
TEST_F(PostgresStudyTest, CopyingBesideAnotherStudyRenumbersItsParticipants) {
  TestDatabase sqlite(Backend::kSqlite, "copy_beside"), postgres(Backend::kPostgres, "beside");
  study::Protocol other = protocol_;
  other.study_id = "other_study";
  {
    TestServer server(other, postgres.target(), postgres.folder());
    bot::BotOptions options{server.url(), other.study_id, 2, 1, 3};
    ASSERT_EQ(bot::RunBots(options, SetFor(other)).completed, 2);
  }
  PlayBots(sqlite.target(), sqlite.folder());
  auto from = store::Database::Open(sqlite.target()).value();
  auto to = store::Database::Open(postgres.target()).value();
  const auto copied =
      store::CopyStudy(*from, *to, protocol_.study_id, study::StoredStepKinds()).value();
  EXPECT_EQ(copied.participant_ids, (std::map<std::int64_t, std::int64_t>{{1, 3}, {2, 4}, {3, 5}}));
  EXPECT_EQ(
      store::ExportAll(*to, protocol_.study_id, study::StoredStepKinds()).value()[1].rows.size(),
      3u);
  EXPECT_EQ(store::ExportAll(*to, other.study_id, study::StoredStepKinds()).value()[1].rows.size(),
            2u);
  EXPECT_EQ(store::StudyIds(*to).value(), (std::vector<std::string>{"demo_driver", "other_study"}));
}

}  // namespace
}  // namespace scalestudy::testing
