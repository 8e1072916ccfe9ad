// Nothing acknowledged is lost: `scalestudy serve` killed with SIGKILL at random moments while bots
// answer, restarted each time on the same database; then every answer a bot saw acknowledged is
// stored exactly once, nothing else is, every participant resumed and completed, and the database
// passes PRAGMA integrity_check. And a full disk gives 503 and never a false acknowledgement.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <map>
#include <random>
#include <set>

#include "../server/test_server.h"
#include "bot/study_bot.h"
#include "environments/set_files.h"
#include "server_process.h"
#include "stored_as_acknowledged.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

class CrashTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("crash");
    db_ = dir_ + "/study.sqlite3";
    json text = ProtocolServedFrom("demo_driver", dir_);
    UseLightSampler(text);
    // As with Prolific: a repeated registration (its reply lost to a kill) resumes the participant.
    text["participants"]["store_recruitment_ids"] = true;
    std::ofstream(dir_ + "/protocol.json") << text.dump(2);
    protocol_ = study::LoadProtocol(dir_ + "/protocol.json").value();
    port_ = FreePort();
    ::setenv("SCALESTUDY_ADMIN_TOKEN", "crash-test-admin-token-0123456789", 1);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::unique_ptr<ServerProcess> Server() {
    return std::make_unique<ServerProcess>(
        SCALESTUDY_BINARY,
        std::vector<std::string>{"--protocol", dir_ + "/protocol.json", "--db", db_, "--port",
                                 std::to_string(port_), "--allow-missing-videos", "--quiet",
                                 "--registrations-per-minute", "0"},  // dozens of bots, one address
        dir_ + "/serve.log", port_);
  }

  // step public id -> (participant id, kind), for the answered steps in the database.
  std::map<std::string, std::pair<std::int64_t, std::string>> AnsweredSteps() {
    std::map<std::string, std::pair<std::int64_t, std::string>> out;
    auto db = store::Database::Open(db_).value();
    auto s = db->Prepare(
                   "SELECT public_id, participant_id, kind FROM steps "
                   "WHERE answered_at IS NOT NULL")
                 .value();
    while (s.Step().value()) out[s.ColumnText(0)] = {s.ColumnInt(1), s.ColumnText(2)};
    return out;
  }
  // (step public id, attempt) of every stored quiz attempt.
  std::set<std::pair<std::string, std::int64_t>> StoredQuizAttempts() {
    std::set<std::pair<std::string, std::int64_t>> out;
    auto db = store::Database::Open(db_).value();
    auto s = db->Prepare(
                   "SELECT s.public_id, a.attempt FROM quiz_attempts a "
                   "JOIN steps s ON s.id = a.step_id")
                 .value();
    while (s.Step().value()) out.emplace(s.ColumnText(0), s.ColumnInt(1));
    return out;
  }
  std::string Log() {
    std::stringstream text;
    text << std::ifstream(dir_ + "/serve.log").rdbuf();
    return text.str();
  }

  std::string dir_, db_;
  study::Protocol protocol_;
  int port_ = 0;
};

TEST_F(CrashTest, SigkillAtRandomMomentsLosesNothingAcknowledged) {
  constexpr int kKills = 24;
  using Clock = std::chrono::steady_clock;
  // The bots' patience follows this test's clock, not a guess of the machine's speed: they retry
  // for as long as the kill loop runs, then for a minute more with the server up.
  std::atomic<Clock::rep> give_up_at{Clock::time_point::max().time_since_epoch().count()};
  auto server = Server();
  ASSERT_TRUE(server->Start()) << Log();
  std::atomic<bool> answering{true};
  std::vector<bot::BotRun> runs;
  std::thread bots([&] {
    // Batches of participants until the kills are done; each bot retries (identical body) while
    // the server is down.
    for (std::uint64_t batch = 0; answering; ++batch) {
      bot::BotOptions options{server->url(), protocol_.study_id, 6, 3, 100 + batch};
      options.think_ms = 15;
      options.keep_trying = [&](int) {
        return Clock::now().time_since_epoch().count() < give_up_at;
      };
      const auto report = bot::RunBots(options, SetFor(protocol_));
      runs.insert(runs.end(), report.runs.begin(), report.runs.end());
    }
  });
  std::mt19937 random(7);
  int kills = 0;
  std::string failure;
  for (; kills < kKills && failure.empty(); ++kills) {
    std::this_thread::sleep_for(
        std::chrono::milliseconds(std::uniform_int_distribution<int>(80, 500)(random)));
    const int status = server->Kill(SIGKILL);
    if (!WIFSIGNALED(status) || WTERMSIG(status) != SIGKILL)
      failure = "kill " + std::to_string(kills) + ": the server had exited by itself";
    else if (!server->Start())
      failure = "restart " + std::to_string(kills) + " failed";
  }
  give_up_at =
      (Clock::now() + (failure.empty() ? std::chrono::minutes(1) : std::chrono::minutes(0)))
          .time_since_epoch()
          .count();
  answering = false;
  bots.join();
  server->Kill(SIGTERM);
  ASSERT_EQ(failure, "") << Log();

  // Every participant completed, through every restart, and what was acknowledged is stored
  // exactly once.
  ASSERT_GE(runs.size(), 6u);
  auto db = store::Database::Open(db_).value();
  const AcknowledgedCounts acknowledged = ExpectStoredExactlyAsAcknowledged(*db, runs);
  auto integrity = db->Prepare("PRAGMA integrity_check").value();
  ASSERT_TRUE(integrity.Step().value());
  EXPECT_EQ(integrity.ColumnText(0), "ok");
  std::cout << "[ crash ] " << kills << " SIGKILLs, " << runs.size() << " participants, "
            << acknowledged.answers << " acknowledged answers and " << acknowledged.quiz_attempts
            << " quiz attempts checked\n";
}

TEST_F(CrashTest, AFullDiskGives503AndNoFalseAcknowledgement) {
  {  // Create the database and the secret once, then measure it.
    auto server = Server();
    ASSERT_TRUE(server->Start()) << Log();
    server->Kill(SIGTERM);
  }
  std::uintmax_t largest = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir_))
    if (entry.path().string().rfind(db_, 0) == 0) largest = std::max(largest, entry.file_size());
  auto server = Server();
  ASSERT_TRUE(server->Start(static_cast<long>(largest) + 256 * 1024)) << Log();
  bot::BotOptions options{server->url(), protocol_.study_id, 1, 1, 5};
  auto report = bot::RunBots(options, SetFor(protocol_));
  ASSERT_EQ(report.completed, 0) << "the limit did not bite";
  const bot::BotRun& run = report.runs.at(0);
  EXPECT_NE(run.error.find("status 503"), std::string::npos) << run.error;
  EXPECT_NE(run.error.find("could not be saved"), std::string::npos) << run.error;
  server->Kill(SIGTERM);

  // What was acknowledged is stored, and nothing more.
  std::set<std::string> acknowledged, stored;
  for (const auto& ack : run.acknowledged)
    if (ack.completed_step) acknowledged.insert(ack.step);
  for (const auto& [step, owner] : AnsweredSteps()) stored.insert(step);
  EXPECT_EQ(stored, acknowledged);
  EXPECT_FALSE(acknowledged.empty());
  std::set<std::pair<std::string, std::int64_t>> attempts;
  for (const auto& ack : run.acknowledged)
    if (ack.kind == "quiz") attempts.emplace(ack.step, ack.quiz_attempt);
  EXPECT_EQ(StoredQuizAttempts(), attempts);
  // With space again, the same participant (the same Prolific id) resumes and completes.
  ASSERT_TRUE(server->Start()) << Log();
  report = bot::RunBots(options, SetFor(protocol_));
  EXPECT_EQ(report.completed, 1) << report.runs.at(0).error;
  server->Kill(SIGTERM);
  auto db = store::Database::Open(db_).value();
  auto s = db->Prepare("SELECT COUNT(*) FROM participants").value();
  s.Step().value();
  EXPECT_EQ(s.ColumnInt(0), 1);
}

}  // namespace
}  // namespace scalestudy::testing
