// The store on both backends: migrations, statements, transactions, the schema's keys, cascades
// and checks, the data migrations, and the aggregates' own contracts (slots, revisions, client
// events, the link secret). Every StoreTest runs on SQLite and on PostgreSQL (test_databases.h);
// SqliteFileTest covers what only the embedded file has (modes, pragmas, its writer lock).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "store/admin_store.h"
#include "store/database.h"
#include "store/migrations.h"
#include "store/participant_store.h"
#include "store/protocol_version_store.h"
#include "store/sqlite_database.h"
#include "store/study_copy.h"
#include "study/steps/step_type.h"
#include "test_databases.h"

namespace scalestudy::store {
namespace {

using testing::Backend;
using testing::TestDatabase;

std::int64_t Count(Database& db, const std::string& sql) {
  auto s = db.Prepare(sql).value();
  EXPECT_TRUE(s.Step().value()) << sql;
  return s.ColumnInt(0);
}

// Whether `table` exists, in either dialect's catalogue.
bool TableExists(Database& db, const std::string& table) {
  return Count(db, db.dialect() == Dialect::kSqlite
                       ? "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = '" +
                             table + "'"
                       : "SELECT count(*) FROM pg_catalog.pg_tables WHERE schemaname = "
                         "current_schema() AND tablename = '" +
                             table + "'") == 1;
}

class StoreTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    if (GetParam() == Backend::kPostgres && testing::SkipWithoutPostgres())
      GTEST_SKIP() << "no PostgreSQL server for tests (SCALESTUDY_TEST_POSTGRES)";
    database_ = std::make_unique<TestDatabase>(GetParam(), "store");
  }
  std::unique_ptr<Database> Open() { return Database::Open(database_->target()).value(); }
  const std::vector<Migration>& Migrations() {
    return BuiltInMigrations(GetParam() == Backend::kSqlite ? Dialect::kSqlite
                                                            : Dialect::kPostgres);
  }

  std::unique_ptr<TestDatabase> database_;
};

INSTANTIATE_TEST_SUITE_P(Backends, StoreTest,
                         ::testing::Values(Backend::kSqlite, Backend::kPostgres),
                         [](const auto& info) { return testing::BackendName(info.param); });

TEST_P(StoreTest, MigratesAFreshDatabaseOnceAndRecordsTheVersion) {
  auto db = Open();
  EXPECT_EQ(SchemaVersion(*db).value(), 0);
  const MigrationReport first = Migrate(*db).value();
  EXPECT_EQ(first.from_version, 0);
  EXPECT_EQ(first.to_version, static_cast<int>(Migrations().size()));
  EXPECT_GE(first.to_version, 11);
  for (const char* table :
       {"studies", "participants", "block_assignments", "steps", "queries", "answers", "ratings",
        "surveys", "quiz_attempts", "client_events", "posterior_snapshots", "deletions",
        "admin_tokens", "admin_sessions", "attention_checks", "link_secrets"})
    EXPECT_TRUE(TableExists(*db, table)) << table;
  const MigrationReport second = Migrate(*db).value();
  EXPECT_EQ(second.from_version, second.to_version);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM schema_migrations"), first.to_version);
  // And again on a new connection.
  db.reset();
  EXPECT_EQ(SchemaVersion(*Open()).value(), first.to_version);
}

TEST_P(StoreTest, AFailingMigrationChangesNothing) {
  auto db = Open();
  std::vector<Migration> migrations = {
      {1, "one", "CREATE TABLE a (x INTEGER);"},
      {2, "two", "CREATE TABLE b (x INTEGER); CREATE TABLE oops ("}};
  auto report = Migrate(*db, migrations);
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.status().message().find("migration 2 (two) failed"), std::string::npos)
      << report.status().message();
  EXPECT_EQ(SchemaVersion(*db).value(), 0);
  EXPECT_FALSE(TableExists(*db, "a"));
  EXPECT_FALSE(TableExists(*db, "b"));
  // With the bad one fixed, both apply.
  migrations[1].sql = "CREATE TABLE b (x INTEGER);";
  EXPECT_EQ(Migrate(*db, migrations)->to_version, 2);
}

TEST_P(StoreTest, RefusesGapsAndNewerDatabases) {
  auto db = Open();
  EXPECT_FALSE(Migrate(*db, {{2, "two", "SELECT 1;"}}).ok());
  ASSERT_TRUE(Migrate(*db, {{1, "one", "SELECT 1;"}, {2, "two", "SELECT 1;"}}).ok());
  auto older = Migrate(*db, {{1, "one", "SELECT 1;"}});
  ASSERT_FALSE(older.ok());
  EXPECT_NE(older.status().message().find("newer than this scalestudy knows"), std::string::npos);
}

// Servers starting together on one new database migrate it once between them.
TEST_P(StoreTest, ConcurrentMigrationsApplyEachVersionOnce) {
  std::vector<std::unique_ptr<Database>> connections;
  for (int i = 0; i < 4; ++i) connections.push_back(Open());
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (auto& db : connections)
    threads.emplace_back([&failures, &db] { failures += Migrate(*db).ok() ? 0 : 1; });
  for (auto& thread : threads) thread.join();
  // SQLite's writers wait for each other (busy timeout); PostgreSQL's take the advisory lock.
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(Count(*Open(), "SELECT count(*) FROM schema_migrations"),
            static_cast<std::int64_t>(Migrations().size()));
}

TEST_P(StoreTest, StatementsBindStepAndReportErrors) {
  auto db = Open();
  ASSERT_TRUE(Migrate(*db).ok());
  const std::string insert_sql =
      "INSERT INTO studies (id, title, protocol_json, protocol_sha256) VALUES (?, ?, ?, ?)";
  {
    auto insert = db->Prepare(insert_sql).value();
    ASSERT_TRUE(insert.Bind(1, std::string_view("demo")).ok());
    ASSERT_TRUE(insert.Bind(2, std::string_view("Demo, with \"quotes\" and 'apostrophes' ?")).ok());
    ASSERT_TRUE(insert.Bind(3, std::string_view("{}")).ok());
    ASSERT_TRUE(insert.Bind(4, std::string_view("abc")).ok());
    ASSERT_TRUE(insert.Run().ok());
    EXPECT_EQ(insert.Changes(), 1);
  }
  // The same primary key again (the cached statement, bound afresh): a constraint error naming
  // the statement, not a crash.
  const Status duplicate = db->Run(insert_sql, "demo", "t", "{}", "abc");
  ASSERT_FALSE(duplicate.ok());
  EXPECT_NE(duplicate.message().find("constraint"), std::string::npos) << duplicate.message();
  EXPECT_NE(duplicate.message().find("INSERT INTO studies"), std::string::npos);
  // Foreign keys are enforced.
  EXPECT_FALSE(db->Exec("INSERT INTO participants (study_id, token_sha256, token_nonce, seed, "
                        "counterbalance_slot) VALUES ('nope', 'x', 'n', 1, 0)")
                   .ok());
  auto select = db->Query("SELECT title, is_open, ?2 * 2.5, ?1 FROM studies WHERE id = ?1", "demo",
                          std::int64_t{3})
                    .value();
  ASSERT_TRUE(select.Step().value());
  EXPECT_EQ(select.ColumnText(0), "Demo, with \"quotes\" and 'apostrophes' ?");
  EXPECT_EQ(select.Type(1), ColumnType::kInteger);
  EXPECT_EQ(select.ColumnInt(1), 1);
  EXPECT_EQ(select.Type(2), ColumnType::kReal);
  EXPECT_DOUBLE_EQ(select.ColumnDouble(2), 7.5);
  EXPECT_EQ(select.ColumnText(3), "demo");
  EXPECT_FALSE(select.Step().value());
  auto bad = db->Prepare("SELEC nothing");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("SELEC nothing"), std::string::npos);
}

// Values survive the round trip exactly: 64-bit integers, doubles to the last bit, NULL apart
// from empty text, and text with any byte but NUL.
TEST_P(StoreTest, ValuesRoundTripExactly) {
  auto db = Open();
  ASSERT_TRUE(db->Exec("CREATE TABLE v (i BIGINT, r DOUBLE PRECISION, t TEXT)").ok());
  const std::int64_t big = (std::int64_t{1} << 62) + 7;
  const double third = 1.0 / 3.0, tiny = 5e-324, minus = -0.30000000000000004;
  const std::string text = "line\nnext, \"quoted\" 'single' \xC3\xA9 ? $1";
  for (const auto& [i, r] : {std::pair{big, third}, std::pair{-big, tiny}, std::pair{0L, minus}})
    ASSERT_TRUE(db->Run("INSERT INTO v (i, r, t) VALUES (?, ?, ?)", i, r, text).ok());
  ASSERT_TRUE(
      db->Run("INSERT INTO v (i, r, t) VALUES (?, ?, ?)", std::nullopt, std::nullopt, "").ok());
  auto rows = db->Prepare("SELECT i, r, t FROM v ORDER BY i NULLS LAST").value();
  std::vector<std::pair<std::int64_t, double>> read;
  while (rows.Step().value()) {
    if (rows.ColumnIsNull(0)) {
      EXPECT_TRUE(rows.ColumnIsNull(1));
      EXPECT_FALSE(rows.ColumnIsNull(2));
      EXPECT_EQ(rows.ColumnText(2), "");
      continue;
    }
    EXPECT_EQ(rows.ColumnText(2), text);
    read.emplace_back(rows.ColumnInt(0), rows.ColumnDouble(1));
  }
  EXPECT_EQ(read,
            (std::vector<std::pair<std::int64_t, double>>{{-big, tiny}, {0, minus}, {big, third}}));
}

// A statement is prepared once per connection and lent again; a statement whose cached copy is
// in use (the same query nested) is prepared apart and still right.
TEST_P(StoreTest, StatementsAreCachedPerConnectionAndNestWhenBusy) {
  auto db = Open();
  ASSERT_TRUE(db->Exec("CREATE TABLE n (x BIGINT)").ok());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(db->Run("INSERT INTO n (x) VALUES (?)", i).ok());
  const std::string sql = "SELECT x FROM n WHERE x >= ? ORDER BY x";
  int pairs = 0;
  for (int round = 0; round < 50; ++round) {
    auto outer = db->Query(sql, 0).value();
    while (outer.Step().value()) {
      auto inner = db->Query(sql, outer.ColumnInt(0)).value();
      while (inner.Step().value()) ++pairs;
    }
  }
  EXPECT_EQ(pairs, 50 * (3 + 2 + 1));
  if (GetParam() == Backend::kPostgres) {
    // Two copies of the query (outer, nested) and the count itself: no statement per call.
    EXPECT_LE(Count(*db, "SELECT count(*) FROM pg_prepared_statements"), 4);
  }
}

TEST_P(StoreTest, TransactionsCommitOrRollBack) {
  auto db = Open();
  ASSERT_TRUE(db->Exec("CREATE TABLE t (x INTEGER)").ok());
  {
    auto tx = Transaction::Begin(*db).value();
    ASSERT_TRUE(db->Exec("INSERT INTO t VALUES (1)").ok());
  }  // destroyed uncommitted: rolled back
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM t"), 0);
  {
    auto tx = Transaction::Begin(*db).value();
    ASSERT_TRUE(db->Exec("INSERT INTO t VALUES (2)").ok());
    ASSERT_TRUE(tx->Commit().ok());
  }
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM t"), 1);
  // A failed statement inside a transaction: the whole transaction is rolled back.
  {
    auto tx = Transaction::Begin(*db).value();
    ASSERT_TRUE(db->Exec("INSERT INTO t VALUES (3)").ok());
    EXPECT_FALSE(db->Exec("INSERT INTO nowhere VALUES (4)").ok());
  }
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM t"), 1);
  // A second connection sees the committed row.
  EXPECT_EQ(Count(*Open(), "SELECT count(*) FROM t"), 1);
}

// Study 's' with participants 1 and 2, each at a query step (10 and 20), in every schema version.
constexpr char kTwoParticipantsWithAQueryStepEach[] = R"(
    INSERT INTO studies (id, title, protocol_json, protocol_sha256) VALUES ('s', 't', '{}', 'h');
    INSERT INTO participants (id, study_id, token_sha256, token_nonce, seed, counterbalance_slot)
      VALUES (1, 's', 'a', 'n1', 1, 0), (2, 's', 'b', 'n2', 2, 1);
    INSERT INTO steps (id, participant_id, step_index, public_id, kind, payload_json) VALUES
      (10, 1, 0, 'p10', 'query', '{}'), (20, 2, 0, 'p20', 'query', '{}');
)";

TEST_P(StoreTest, DeletingAParticipantCascadesToTheirRowsOnly) {
  auto db = Open();
  ASSERT_TRUE(Migrate(*db).ok());
  ASSERT_TRUE(db->Exec(std::string(kTwoParticipantsWithAQueryStepEach) + R"(
    INSERT INTO queries (step_id, block_position, query_index, role, feedback, epsilon, algorithm, trajectory_a, trajectory_b)
      VALUES (10, 0, 0, 'learning', 'scale', 0.1, 'information', 'd000', 'd001'),
             (20, 0, 0, 'learning', 'scale', 0.1, 'information', 'd000', 'd001');
    INSERT INTO answers (step_id, level, value) VALUES (10, 15, 0.5), (20, 3, -0.7);
    INSERT INTO client_events (participant_id, step_id, kind) VALUES (1, 10, 'play'), (2, 20, 'play');
  )")
                  .ok());
  ASSERT_TRUE(db->Exec("DELETE FROM participants WHERE id = 1").ok());
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM steps"), 1);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM answers"), 1);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM answers WHERE step_id = 20"), 1);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM client_events"), 1);
  // CHECK constraints reject impossible values.
  EXPECT_FALSE(db->Exec("INSERT INTO ratings (step_id, block_position, trajectory, rating) VALUES "
                        "(20, 0, 'd000', 6)")
                   .ok());
  EXPECT_FALSE(db->Exec("UPDATE participants SET status = 'lost' WHERE id = 2").ok());
}

// A deleted participant's id is never given again (SQLite gave the highest one again until
// migration 18): earlier exports, the participant's records and the audit log name it. The
// rebuilt participants table keeps every row and the cascades to the tables that refer to it.
TEST_P(StoreTest, ADeletedParticipantsIdIsNotGivenAgain) {
  auto db = Open();
  const std::vector<Migration> before(Migrations().begin(), Migrations().begin() + 17);
  ASSERT_EQ(Migrate(*db, before)->to_version, 17);
  if (GetParam() == Backend::kSqlite) {  // explicit ids would not move PostgreSQL's identity
    ASSERT_TRUE(db->Exec(kTwoParticipantsWithAQueryStepEach).ok());
  }
  ASSERT_TRUE(Migrate(*db).ok());
  ASSERT_TRUE(ProtocolVersionStore(*db).InsertStudy("s2", "Other", {"{}", "h", "set"}, true).ok());
  NewParticipant p;
  p.study_id = "s2";
  std::vector<std::int64_t> ids;
  for (const char* token : {"x", "y"}) {
    p.token_sha256 = token;
    p.token_nonce = token;
    ids.push_back(ParticipantStore(*db).InsertParticipant(p).value());
  }
  ASSERT_TRUE(db->Run("DELETE FROM participants WHERE id = ?", ids.back()).ok());
  p.token_sha256 = p.token_nonce = "z";
  EXPECT_GT(ParticipantStore(*db).InsertParticipant(p).value(), ids.back());
  if (GetParam() == Backend::kSqlite) {
    EXPECT_EQ(ids.front(), 3);  // after the two kept by the rebuild
    EXPECT_EQ(Count(*db, "SELECT count(*) FROM steps WHERE participant_id IN (1, 2)"), 2);
    ASSERT_TRUE(db->Exec("DELETE FROM participants WHERE id = 1").ok());
    EXPECT_EQ(Count(*db, "SELECT count(*) FROM steps"), 1);  // the cascade still reaches steps
  }
}

// Migration 7 lets steps.kind be 'attention_check' and 16 any kind (SQLite rebuilds the table,
// PostgreSQL changes the CHECK): a database with steps, queries, answers and quiz attempts keeps
// every row, and the cascades from participants still reach every table that refers to steps.
TEST_P(StoreTest, TheAttentionCheckMigrationKeepsEveryStepAndTheCascades) {
  auto db = Open();
  const std::vector<Migration> first_six(Migrations().begin(), Migrations().begin() + 6);
  ASSERT_EQ(Migrate(*db, first_six)->to_version, 6);
  ASSERT_TRUE(db->Exec(std::string(kTwoParticipantsWithAQueryStepEach) + R"(
    INSERT INTO queries (step_id, block_position, query_index, role, feedback, epsilon, algorithm, trajectory_a, trajectory_b, score)
      VALUES (10, 0, 0, 'learning', 'scale', 0.1, 'information', 'd000', 'd001', 0.25),
             (20, 0, 0, 'validation', 'scale', 0.1, 'random', 'd002', 'd003', NULL);
    INSERT INTO answers (step_id, level, value) VALUES (10, 2, -0.8), (20, 3, -0.7);
    INSERT INTO quiz_attempts (step_id, attempt, request_sha256, response_json, correct)
      VALUES (10, 1, 'h', '{}', 0);
  )")
                  .ok());
  ASSERT_TRUE(Migrate(*db).ok());
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM steps WHERE kind = 'query'"), 2);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM answers"), 2);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM quiz_attempts"), 1);
  if (GetParam() == Backend::kSqlite) {
    EXPECT_EQ(Count(*db, "PRAGMA foreign_keys"), 1);
  }
  const std::string step =
      "INSERT INTO steps (id, participant_id, step_index, public_id, kind, "
      "payload_json) VALUES (";
  EXPECT_TRUE(db->Exec(step + "30, 1, 1, 'p30', 'attention_check', '{}')").ok());
  // 0016: the database lists no kinds (the server registers them and writes only those).
  EXPECT_TRUE(db->Exec(step + "31, 1, 2, 'p31', 'practice', '{}')").ok());
  EXPECT_FALSE(db->Exec(step + "32, 1, 1, 'p32', 'query', '{}')").ok());  // (participant, index)
  ASSERT_TRUE(db->Exec("INSERT INTO attention_checks (step_id, block_position, check_index, "
                       "trajectory_a, trajectory_b, expect, level, value, passed) VALUES "
                       "(30, 0, 0, 'd1', 'd1', 'equal', 10, 0, 1)")
                  .ok());
  EXPECT_FALSE(db->Exec("INSERT INTO attention_checks (step_id, block_position, check_index, "
                        "trajectory_a, trajectory_b, expect, level, value, passed) VALUES "
                        "(20, 0, 0, 'd1', 'd1', 'left', 10, 0, 1)")
                   .ok());
  ASSERT_TRUE(db->Exec("DELETE FROM participants WHERE id = 1").ok());
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM steps"), 1);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM answers"), 1);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM quiz_attempts"), 0);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM attention_checks"), 0);
}

// Migration 4 renames the stored feedback 'soft' to 'soft_choice': a database with answers keeps
// every row, and the foreign keys still cascade afterwards.
TEST_P(StoreTest, TheSoftChoiceRenameKeepsEveryRowAndTheForeignKeys) {
  auto db = Open();
  const std::vector<Migration> first_three(Migrations().begin(), Migrations().begin() + 3);
  ASSERT_EQ(Migrate(*db, first_three)->to_version, 3);
  ASSERT_TRUE(db->Exec(std::string(kTwoParticipantsWithAQueryStepEach) + R"(
    INSERT INTO queries (step_id, block_position, query_index, role, feedback, epsilon, algorithm, trajectory_a, trajectory_b, score)
      VALUES (10, 0, 0, 'learning', 'soft', 1, 'information', 'd000', 'd001', 0.25),
             (20, 0, 0, 'learning', 'scale', 0.1, 'regret', 'd002', 'd003', NULL);
    INSERT INTO answers (step_id, level, value) VALUES (10, 2, 1), (20, 3, -0.7);
  )")
                  .ok());
  ASSERT_TRUE(Migrate(*db).ok());
  EXPECT_EQ(Count(*db,
                  "SELECT count(*) FROM queries WHERE step_id = 10 AND feedback = "
                  "'soft_choice' AND score = 0.25 AND trajectory_b = 'd001'"),
            1);
  EXPECT_EQ(Count(*db,
                  "SELECT count(*) FROM queries WHERE step_id = 20 AND feedback = 'scale' "
                  "AND algorithm = 'regret' AND score IS NULL"),
            1);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM answers"), 2);
  if (GetParam() == Backend::kSqlite) {
    EXPECT_EQ(Count(*db, "PRAGMA foreign_keys"), 1);
  }
  ASSERT_TRUE(db->Exec("INSERT INTO steps (id, participant_id, step_index, public_id, kind, "
                       "payload_json) VALUES (30, 2, 1, 'p30', 'query', '{}')")
                  .ok());
  const std::string insert =
      "INSERT INTO queries (step_id, block_position, query_index, role, feedback, epsilon, "
      "algorithm, trajectory_a, trajectory_b) VALUES (30, 0, 1, 'learning', '";
  EXPECT_FALSE(db->Exec(insert + "soft', 1, 'random', 'x', 'y')").ok());  // the old name
  EXPECT_TRUE(db->Exec(insert + "soft_choice', 1, 'random', 'x', 'y')").ok());
  ASSERT_TRUE(db->Exec("DELETE FROM participants WHERE id = 1").ok());
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM queries"), 2);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM answers"), 1);
  // An answer still needs its query.
  EXPECT_FALSE(db->Exec("INSERT INTO answers (step_id, level, value) VALUES (99, 1, 0)").ok());
}

// Migration 11's counter starts after the slots a study already gave.
TEST_P(StoreTest, TheReplicaMigrationContinuesTheSlots) {
  auto db = Open();
  const std::vector<Migration> first_ten(Migrations().begin(), Migrations().begin() + 10);
  ASSERT_EQ(Migrate(*db, first_ten)->to_version, 10);
  ASSERT_TRUE(db->Exec(kTwoParticipantsWithAQueryStepEach).ok());
  ASSERT_TRUE(Migrate(*db).ok());
  EXPECT_EQ(Count(*db, "SELECT next_counterbalance_slot FROM studies WHERE id = 's'"), 2);
  EXPECT_EQ(ParticipantStore(*db).TakeCounterbalanceSlot("s").value(), 2);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM participants WHERE revision = 0"), 2);
}

// Registrations on many connections at once (servers sharing the database): every committed
// one has its own slot, and the slots have no gaps even where some registrations rolled back.
TEST_P(StoreTest, SlotsAreDistinctAndGapFreeAcrossConnections) {
  ASSERT_TRUE(Migrate(*Open()).ok());
  ASSERT_TRUE(Open()
                  ->Exec("INSERT INTO studies (id, title, protocol_json, protocol_sha256) "
                         "VALUES ('s', 't', '{}', 'h')")
                  .ok());
  std::mutex writers;  // SQLite's connections of one process queue on it, as in a pool
  std::vector<std::unique_ptr<Database>> connections;
  for (int t = 0; t < 6; ++t)
    connections.push_back(Database::Open(database_->target(), {.writers = &writers}).value());
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t)
    threads.emplace_back([&, t] {
      Database& db = *connections[static_cast<size_t>(t)];
      for (int i = 0; i < 20; ++i) {
        auto tx = Transaction::Begin(db);
        if (!tx.ok()) {
          ++failures;
          continue;
        }
        ParticipantStore store(db);
        auto slot = store.TakeCounterbalanceSlot("s");
        if (!slot.ok()) {
          ++failures;
          continue;
        }
        if (i % 5 == 4) continue;  // rolled back: the slot is given back
        NewParticipant p;
        p.study_id = "s";
        p.token_sha256 = "t" + std::to_string(t) + "_" + std::to_string(i);
        p.token_nonce = "n";
        p.counterbalance_slot = *slot;
        if (!store.InsertParticipant(p).ok() || !(*tx)->Commit().ok()) ++failures;
      }
    });
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures, 0);
  auto db = Open();
  auto slots = db->Prepare("SELECT counterbalance_slot FROM participants ORDER BY 1").value();
  std::vector<std::int64_t> taken;
  while (slots.Step().value()) taken.push_back(slots.ColumnInt(0));
  std::vector<std::int64_t> expected(6 * 16);
  for (size_t i = 0; i < expected.size(); ++i) expected[i] = static_cast<std::int64_t>(i);
  EXPECT_EQ(taken, expected);
}

// A participant's progress is written only at the revision it was read at: the second of two
// servers that read revision 0 is refused and changes nothing.
TEST_P(StoreTest, AStaleRevisionIsRefused) {
  auto db = Open();
  ASSERT_TRUE(Migrate(*db).ok());
  ASSERT_TRUE(db->Exec(kTwoParticipantsWithAQueryStepEach).ok());
  auto other = Open();
  ParticipantStore first(*db), second(*other);
  ASSERT_EQ(first.Revision(1).value(), 0);
  ASSERT_TRUE(first.UpdateProgress(1, 0, 3, study::ParticipantStatus::kInProgress).ok());
  const Status stale = second.UpdateProgress(1, 0, 7, study::ParticipantStatus::kCompleted);
  EXPECT_EQ(stale.code(), base::StatusCode::kConflict);
  EXPECT_EQ(stale.field(), "revision");
  EXPECT_EQ(second.Revision(1).value(), 1);
  auto row = second.FindParticipantByTokenHash("a").value().value();
  EXPECT_EQ(row.current_step, 3);
  EXPECT_EQ(row.status, study::ParticipantStatus::kInProgress);
  EXPECT_EQ(row.revision, 1);
  EXPECT_TRUE(second.UpdateProgress(1, 1, 4, study::ParticipantStatus::kCompleted).ok());
  EXPECT_EQ(Count(*db,
                  "SELECT count(*) FROM participants WHERE id = 1 AND completed_at IS NOT "
                  "NULL AND revision = 2"),
            1);
  ASSERT_TRUE(first.DeleteParticipant("s", 1, study::DeletionReason::kAdmin).value());
  EXPECT_FALSE(first.Revision(1).value().has_value());
}

TEST_P(StoreTest, AClientEventSentTwiceIsStoredOnce) {
  auto db = Open();
  ASSERT_TRUE(Migrate(*db).ok());
  ASSERT_TRUE(db->Exec(kTwoParticipantsWithAQueryStepEach).ok());
  ParticipantStore store(*db);
  const ClientEventRow event{
      "p10", study::ClientEventKind::kReplay, "{\"n\": 1}", 1500000000000, "tab", 1};
  EXPECT_TRUE(store.InsertClientEvent(1, event).value());
  EXPECT_FALSE(store.InsertClientEvent(1, event).value());
  ClientEventRow elsewhere = event;
  elsewhere.step_public_id = "p20";  // another participant's step: stored without a step
  elsewhere.seq = 2;
  EXPECT_TRUE(store.InsertClientEvent(1, elsewhere).value());
  EXPECT_EQ(store.CountClientEvents(1).value(), 2);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM client_events WHERE step_id IS NULL"), 1);
}

// The first server's link-secret fingerprint stays; another one is told what is stored.
TEST_P(StoreTest, TheLinkSecretFingerprintIsSettledOnce) {
  auto db = Open();
  ASSERT_TRUE(Migrate(*db).ok());
  EXPECT_EQ(AdminStore(*db).SettleLinkSecretFingerprint("first").value(), "first");
  EXPECT_EQ(AdminStore(*Open()).SettleLinkSecretFingerprint("second").value(), "first");
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM link_secrets"), 1);
}

TEST_P(StoreTest, AStudyIsStoredOnceAndKeepsEveryProtocolVersion) {
  auto db = Open();
  ASSERT_TRUE(Migrate(*db).ok());
  ProtocolVersionStore versions(*db);
  AdminStore admin(*db);
  ASSERT_TRUE(versions.InsertStudy("s", "Title", {"{}", "h1", "set"}, false).ok());
  ASSERT_TRUE(versions.InsertStudy("s", "Other", {"{\"a\": 1}", "h2", "set"}, true).ok());
  EXPECT_EQ(admin.StoredProtocolSha256("s").value(), "h1");  // the first one stays
  EXPECT_FALSE(admin.IsOpen("s").value());
  NewParticipant p;
  p.study_id = "s";
  p.token_sha256 = "x";
  p.token_nonce = "n";
  ASSERT_GT(ParticipantStore(*db).InsertParticipant(p).value(), 0);
  EXPECT_TRUE(versions.InsertVersion("s", 2, {"{\"b\": 2}", "h3", "set"}).value());
  EXPECT_FALSE(versions.InsertVersion("s", 2, {"{\"c\": 3}", "h4", "set"}).value());  // taken
  ASSERT_TRUE(versions.MakeCurrent("s", 2, "Second", std::nullopt).ok());
  EXPECT_EQ(versions.CurrentVersion("s").value(), 2);
  EXPECT_EQ(admin.StoredProtocolSha256("s").value(), "h3");
  EXPECT_FALSE(admin.IsOpen("s").value());  // no `open`: unchanged
  p.token_sha256 = "y";
  p.protocol_version = 2;
  ASSERT_GT(ParticipantStore(*db).InsertParticipant(p).value(), 0);
  p.token_sha256 = "z";
  p.preview = true;
  ASSERT_GT(ParticipantStore(*db).InsertParticipant(p).value(), 0);
  auto rows = versions.Versions("s").value();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].version, 1);
  EXPECT_EQ(rows[0].protocol_sha256, "h1");
  EXPECT_EQ(rows[0].participants, 1);
  EXPECT_EQ(rows[1].participants, 2);
  EXPECT_EQ(rows[1].previews, 1);
  EXPECT_EQ(ParticipantStore(*db).FindParticipantByTokenHash("y").value()->protocol_version, 2);
  ASSERT_TRUE(versions.ReplaceVersion("s", 2, {"{}", "h5", "other set"}).ok());
  EXPECT_EQ(versions.Versions("s").value()[1].trajectory_set_sha256, "other set");
  EXPECT_TRUE(versions.Versions("unknown").value().empty());
}

// copy-db copies every column of every table of a study: a migration that adds one must add it
// to study_copy.cc too, or this fails.
TEST_P(StoreTest, CopyStudyKnowsEveryColumnOfTheSchema) {
  auto db = Open();
  ASSERT_TRUE(Migrate(*db).ok());
  const bool sqlite = GetParam() == Backend::kSqlite;
  auto columns_of = [&](const std::string& table) {
    std::set<std::string> names;
    auto s = db->Query(sqlite ? "SELECT name FROM pragma_table_info(?)"
                              : "SELECT column_name FROM information_schema.columns WHERE "
                                "table_schema = current_schema() AND table_name = ?",
                       table)
                 .value();
    while (s.Step().value()) names.insert(s.ColumnText(0));
    return names;
  };
  std::set<std::string> copied_tables;
  for (const auto& [table, columns] : CopiedColumns(study::StepTables())) {
    copied_tables.insert(table);
    EXPECT_EQ(std::set<std::string>(columns.begin(), columns.end()), columns_of(table)) << table;
  }
  auto tables = db->Prepare(sqlite ? "SELECT name FROM sqlite_master WHERE type = 'table' AND "
                                     "name NOT LIKE 'sqlite_%'"
                                   : "SELECT tablename FROM pg_catalog.pg_tables WHERE "
                                     "schemaname = current_schema()")
                    .value();
  // The server's own: access (tokens, sessions, accounts and their memberships), the secret's
  // fingerprint and the audit log, which stays with the server a study was run on.
  const std::set<std::string> not_a_studys = {"schema_migrations", "admin_tokens", "admin_sessions",
                                              "link_secrets",      "accounts",     "study_members",
                                              "audit_log"};
  while (tables.Step().value()) {
    const std::string table = tables.ColumnText(0);
    EXPECT_TRUE(copied_tables.count(table) || not_a_studys.count(table))
        << table << " is neither copied with a study nor the database's own";
  }
}

// --- SQLite's file ---------------------------------------------------------------------------

class SqliteFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() /
             ("scalestudy_store_test_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".db"))
                .string();
    std::filesystem::remove(path_);
  }
  void TearDown() override {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix);
  }
  std::unique_ptr<SqliteDatabase> Open() { return SqliteDatabase::Open(path_, {}).value(); }

  std::string path_;
};

// What a study stores is for its experimenters: a new database, its WAL and shared memory, and
// a backup of it are readable by their owner only, whatever the umask lets through.
TEST_F(SqliteFileTest, FilesItCreatesAreTheOwnersOnly) {
  const mode_t umask_before = ::umask(022);
  const std::string backup = path_ + ".backup";
  {
    auto db = Open();
    ASSERT_TRUE(Migrate(*db).ok());
    ASSERT_TRUE(db->Run("INSERT INTO studies (id, title, protocol_json, protocol_sha256) VALUES "
                        "('s', 't', '{}', 'x')")
                    .ok());
    ASSERT_TRUE(db->BackupTo(backup).ok());
    for (const std::string& file : {path_, path_ + "-wal", path_ + "-shm", backup}) {
      struct stat info {};
      ASSERT_EQ(::stat(file.c_str(), &info), 0) << file;
      EXPECT_EQ(info.st_mode & 0777, 0600u) << file;
    }
  }
  ::umask(umask_before);
  std::filesystem::remove(backup);
  // A file that is there already is opened as it is (an administrator's chmod stays).
  ::chmod(path_.c_str(), 0640);
  Open();
  struct stat info {};
  ASSERT_EQ(::stat(path_.c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0640u);
}

TEST_F(SqliteFileTest, OpensWithWalFullSyncForeignKeysAndBusyTimeout) {
  auto db = Open();
  auto mode = db->Prepare("PRAGMA journal_mode").value();
  ASSERT_TRUE(mode.Step().value());
  EXPECT_EQ(mode.ColumnText(0), "wal");
  EXPECT_EQ(Count(*db, "PRAGMA synchronous"), 2);  // FULL
  EXPECT_EQ(Count(*db, "PRAGMA foreign_keys"), 1);
  EXPECT_EQ(Count(*db, "PRAGMA busy_timeout"), 5000);
}

// Writers that share a `writers` mutex queue on it: with SQLite's busy timeout at 0, concurrent
// BEGIN IMMEDIATE on separate connections fails at once (SQLITE_BUSY) unless they do.
TEST_F(SqliteFileTest, TransactionsSharingAWritersMutexNeverMeetSqlitesLock) {
  ASSERT_TRUE(Open()->Exec("CREATE TABLE t (x INTEGER)").ok());
  auto run = [&](std::mutex* writers) {
    std::atomic<int> committed{0}, busy{0};
    // Opened before any thread writes: opening runs PRAGMAs, which with no busy timeout could
    // meet another connection's write lock themselves (what is measured is the transactions).
    std::vector<std::unique_ptr<Database>> connections;
    for (int t = 0; t < 4; ++t)
      connections.push_back(
          Database::Open(path_, {.busy_timeout_ms = 0, .writers = writers}).value());
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
      threads.emplace_back([&, t] {
        Database* db = connections[static_cast<size_t>(t)].get();
        for (int i = 0; i < 100; ++i) {
          auto tx = Transaction::Begin(*db);
          if (!tx.ok()) {
            ++busy;
            continue;
          }
          if (db->Run("INSERT INTO t VALUES (?)", t * 1000 + i).ok() && (*tx)->Commit().ok())
            ++committed;
          else
            ++busy;
        }
      });
    for (auto& thread : threads) thread.join();
    return std::make_pair(committed.load(), busy.load());
  };
  std::mutex writers;
  EXPECT_EQ(run(&writers), std::make_pair(400, 0));
  // Without it the same writers collide (this shows the test can fail).
  int collisions = 0;
  for (int attempt = 0; attempt < 5 && collisions == 0; ++attempt) collisions = run(nullptr).second;
  EXPECT_GT(collisions, 0);
  EXPECT_GE(Count(*Open(), "SELECT count(*) FROM t"), 400);
}

// --- PostgreSQL's placeholders and URIs --------------------------------------------------------

TEST(PostgresPlaceholdersTest, QuestionMarksBecomeNumberedParametersOutsideQuotes) {
  int count = 0;
  EXPECT_EQ(PostgresPlaceholders("SELECT ? , ?, 'what?' FROM t WHERE \"a?\" = ?", &count),
            "SELECT $1 , $2, 'what?' FROM t WHERE \"a?\" = $3");
  EXPECT_EQ(count, 3);
  EXPECT_EQ(PostgresPlaceholders("UPDATE p SET a = ?1, b = ?2 WHERE c = ?2 AND d = ?12", &count),
            "UPDATE p SET a = $1, b = $2 WHERE c = $2 AND d = $12");
  EXPECT_EQ(count, 12);
  EXPECT_EQ(PostgresPlaceholders("SELECT 'it''s ?', ?", &count), "SELECT 'it''s ?', $1");
  EXPECT_EQ(count, 1);
}

TEST(PostgresUriTest, APasswordInTheUriIsRefusedAndTheTargetsAreTold) {
  EXPECT_TRUE(IsPostgresTarget("postgresql://u@h/db"));
  EXPECT_TRUE(IsPostgresTarget("postgres://u@h/db"));
  EXPECT_FALSE(IsPostgresTarget("data/postgresql.sqlite3"));
  auto refused = Database::Open("postgresql://user:secret@127.0.0.1:1/db");
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), base::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("PGPASSWORD"), std::string::npos);
  EXPECT_EQ(refused.status().message().find("secret"), std::string::npos);
  // Nothing listens on port 1: unavailable, saying where.
  auto unreachable = Database::Open("postgresql://user@127.0.0.1:1/db");
  ASSERT_FALSE(unreachable.ok());
  EXPECT_EQ(unreachable.status().code(), base::StatusCode::kUnavailable);
  EXPECT_NE(unreachable.status().message().find("127.0.0.1:1"), std::string::npos);
}

}  // namespace
}  // namespace scalestudy::store
