#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "store/database.h"
#include "store/migrations.h"

namespace scalestudy::store {
namespace {

class StoreTest : public ::testing::Test {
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
  std::unique_ptr<Database> Open() { return std::move(Database::Open(path_).value()); }

  std::int64_t Count(Database& db, const std::string& sql) {
    auto s = db.Prepare(sql).value();
    EXPECT_TRUE(s.Step().value());
    return s.ColumnInt(0);
  }

  std::string path_;
};

// What a study stores is for its experimenters: a new database, its WAL and shared memory, and
// a backup of it are readable by their owner only, whatever the umask lets through.
TEST_F(StoreTest, FilesItCreatesAreTheOwnersOnly) {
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

TEST_F(StoreTest, OpensWithWalFullSyncForeignKeysAndBusyTimeout) {
  auto db = Open();
  auto mode = db->Prepare("PRAGMA journal_mode").value();
  ASSERT_TRUE(mode.Step().value());
  EXPECT_EQ(mode.ColumnText(0), "wal");
  EXPECT_EQ(Count(*db, "PRAGMA synchronous"), 2);  // FULL
  EXPECT_EQ(Count(*db, "PRAGMA foreign_keys"), 1);
  EXPECT_EQ(Count(*db, "PRAGMA busy_timeout"), 5000);
}

TEST_F(StoreTest, MigratesAFreshDatabaseOnceAndRecordsTheVersion) {
  auto db = Open();
  EXPECT_EQ(SchemaVersion(*db).value(), 0);
  const MigrationReport first = Migrate(*db).value();
  EXPECT_EQ(first.from_version, 0);
  EXPECT_EQ(first.to_version, static_cast<int>(BuiltInMigrations().size()));
  EXPECT_GE(first.to_version, 1);
  for (const char* table :
       {"studies", "participants", "block_assignments", "steps", "queries", "answers", "ratings",
        "surveys", "quiz_attempts", "client_events", "posterior_snapshots", "deletions"}) {
    EXPECT_EQ(
        Count(*db, std::string("SELECT count(*) FROM sqlite_master WHERE name = '") + table + "'"),
        1)
        << table;
  }
  const MigrationReport second = Migrate(*db).value();
  EXPECT_EQ(second.from_version, second.to_version);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM schema_migrations"), first.to_version);
  // And again after reopening.
  db.reset();
  auto reopened = Open();
  EXPECT_EQ(SchemaVersion(*reopened).value(), first.to_version);
}

TEST_F(StoreTest, AFailingMigrationChangesNothing) {
  auto db = Open();
  std::vector<Migration> migrations = {
      {1, "one", "CREATE TABLE a (x INTEGER);"},
      {2, "two", "CREATE TABLE b (x INTEGER); CREATE TABLE oops ("}};
  auto report = Migrate(*db, migrations);
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.status().message().find("migration 2 (two) failed"), std::string::npos)
      << report.status().message();
  EXPECT_EQ(SchemaVersion(*db).value(), 0);
  EXPECT_EQ(Count(*db, "SELECT count(*) FROM sqlite_master WHERE name IN ('a', 'b')"), 0);
  // With the bad one fixed, both apply.
  migrations[1].sql = "CREATE TABLE b (x INTEGER);";
  EXPECT_EQ(Migrate(*db, migrations)->to_version, 2);
}

TEST_F(StoreTest, RefusesGapsAndNewerDatabases) {
  auto db = Open();
  EXPECT_FALSE(Migrate(*db, {{2, "two", "SELECT 1;"}}).ok());
  ASSERT_TRUE(Migrate(*db, {{1, "one", "SELECT 1;"}, {2, "two", "SELECT 1;"}}).ok());
  auto older = Migrate(*db, {{1, "one", "SELECT 1;"}});
  ASSERT_FALSE(older.ok());
  EXPECT_NE(older.status().message().find("newer than this scalestudy knows"), std::string::npos);
}

TEST_F(StoreTest, StatementsBindStepAndReportErrors) {
  auto db = Open();
  ASSERT_TRUE(Migrate(*db).ok());
  auto insert =
      db->Prepare(
            "INSERT INTO studies (id, title, protocol_json, protocol_sha256) VALUES (?, ?, ?, ?)")
          .value();
  ASSERT_TRUE(insert.Bind(1, std::string_view("demo")).ok());
  ASSERT_TRUE(insert.Bind(2, std::string_view("Demo, with \"quotes\"")).ok());
  ASSERT_TRUE(insert.Bind(3, std::string_view("{}")).ok());
  ASSERT_TRUE(insert.Bind(4, std::string_view("abc")).ok());
  ASSERT_TRUE(insert.Run().ok());
  // The same primary key again: a constraint error naming the statement, not a crash.
  ASSERT_TRUE(insert.Reset().ok());
  const Status duplicate = insert.Run();
  ASSERT_FALSE(duplicate.ok());
  EXPECT_NE(duplicate.message().find("constraint"), std::string::npos) << duplicate.message();
  // Foreign keys are enforced.
  EXPECT_FALSE(db->Exec("INSERT INTO participants (study_id, token_sha256, token_nonce, seed, "
                        "counterbalance_slot) VALUES ('nope', 'x', 'n', 1, 0)")
                   .ok());
  auto select = db->Prepare("SELECT title, is_open FROM studies WHERE id = ?").value();
  ASSERT_TRUE(select.Bind(1, std::string_view("demo")).ok());
  ASSERT_TRUE(select.Step().value());
  EXPECT_EQ(select.ColumnText(0), "Demo, with \"quotes\"");
  EXPECT_EQ(select.ColumnInt(1), 1);
  EXPECT_FALSE(select.Step().value());
  auto bad = db->Prepare("SELEC nothing");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("SELEC nothing"), std::string::npos);
}

TEST_F(StoreTest, TransactionsCommitOrRollBack) {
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
  // A second connection sees the committed row (WAL readers).
  auto other = Open();
  EXPECT_EQ(Count(*other, "SELECT count(*) FROM t"), 1);
}

// Writers that share a `writers` mutex queue on it: with SQLite's busy timeout at 0, concurrent
// BEGIN IMMEDIATE on separate connections fails at once (SQLITE_BUSY) unless they do.
TEST_F(StoreTest, TransactionsSharingAWritersMutexNeverMeetSqlitesLock) {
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
  auto db = Open();
  EXPECT_GE(Count(*db, "SELECT count(*) FROM t"), 400);
}

// Study 's' with participants 1 and 2, each at a query step (10 and 20), in every schema version.
constexpr char kTwoParticipantsWithAQueryStepEach[] = R"(
    INSERT INTO studies (id, title, protocol_json, protocol_sha256) VALUES ('s', 't', '{}', 'h');
    INSERT INTO participants (id, study_id, token_sha256, token_nonce, seed, counterbalance_slot)
      VALUES (1, 's', 'a', 'n1', 1, 0), (2, 's', 'b', 'n2', 2, 1);
    INSERT INTO steps (id, participant_id, step_index, public_id, kind, payload_json) VALUES
      (10, 1, 0, 'p10', 'query', '{}'), (20, 2, 0, 'p20', 'query', '{}');
)";

TEST_F(StoreTest, DeletingAParticipantCascadesToTheirRowsOnly) {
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
}

// Migration 7 rebuilds steps so that its kind may be 'attention_check': a database with steps,
// queries, answers and quiz attempts keeps every row, and the cascades from participants still
// reach every table that refers to steps.
TEST_F(StoreTest, TheAttentionCheckMigrationKeepsEveryStepAndTheCascades) {
  auto db = Open();
  const std::vector<Migration> first_six(BuiltInMigrations().begin(),
                                         BuiltInMigrations().begin() + 6);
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
  EXPECT_EQ(Count(*db, "PRAGMA foreign_keys"), 1);
  const std::string step =
      "INSERT INTO steps (id, participant_id, step_index, public_id, kind, "
      "payload_json) VALUES (";
  EXPECT_TRUE(db->Exec(step + "30, 1, 1, 'p30', 'attention_check', '{}')").ok());
  EXPECT_FALSE(db->Exec(step + "31, 1, 2, 'p31', 'video', '{}')").ok());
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

// Migration 4 renames the stored feedback 'soft' to 'soft_choice' by rebuilding the queries table:
// a database with answers keeps every row, and the foreign keys still cascade afterwards.
TEST_F(StoreTest, TheSoftChoiceRenameKeepsEveryRowAndTheForeignKeys) {
  auto db = Open();
  const std::vector<Migration> first_three(BuiltInMigrations().begin(),
                                           BuiltInMigrations().begin() + 3);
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
  EXPECT_EQ(Count(*db, "PRAGMA foreign_keys"), 1);  // on again after migrating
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

}  // namespace
}  // namespace scalestudy::store
