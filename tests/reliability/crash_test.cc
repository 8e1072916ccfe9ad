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

namespace scalestudy::testing {
namespace {

using nlohmann::json;

class CrashTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("crash");
    db_ = dir_ + "/study.sqlite3";
    // The demo protocol with its features file here (the videos are not needed by bots).
    const study::Protocol shipped = ShippedProtocol("demo_driver");
    ASSERT_TRUE(environments::WriteFeaturesCsv(SetFor(shipped), dir_ + "/features.csv").ok());
    json text = json::parse(
        std::ifstream(std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols/demo_driver.json"));
    text["trajectories"]["features"] = dir_ + "/features.csv";
    text["trajectories"]["videos"] = dir_;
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
                                 std::to_string(port_), "--allow-missing-videos", "--quiet"},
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
      // Patient enough for several kills in a row while the machine is busy (ctest -j, ASan).
      options.max_attempts = 20;
      const auto report = bot::RunBots(options, SetFor(protocol_));
      runs.insert(runs.end(), report.runs.begin(), report.runs.end());
    }
  });
  std::mt19937 random(7);
  int kills = 0;
  for (; kills < kKills; ++kills) {
    std::this_thread::sleep_for(
        std::chrono::milliseconds(std::uniform_int_distribution<int>(80, 500)(random)));
    const int status = server->Kill(SIGKILL);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    ASSERT_TRUE(server->Start()) << "restart " << kills << "\n" << Log();
  }
  answering = false;
  bots.join();
  server->Kill(SIGTERM);

  // Every participant completed, through every restart.
  ASSERT_GE(runs.size(), 6u);
  int answers_seen = 0;
  std::set<std::string> acknowledged;
  for (const auto& run : runs) {
    EXPECT_TRUE(run.completed) << run.index << ": " << run.error;
    for (const auto& [step, kind] : run.acknowledged) {
      // Only a quiz step is answered more than once (a wrong attempt, then the right one).
      EXPECT_TRUE(acknowledged.insert(step).second || kind == "quiz")
          << "acknowledged twice: " << step;
      answers_seen += kind == "query";
    }
  }
  // Stored exactly what was acknowledged: no acknowledged answer missing, none extra.
  const auto answered = AnsweredSteps();
  std::set<std::string> stored;
  for (const auto& [step, owner] : answered) stored.insert(step);
  EXPECT_EQ(stored, acknowledged);
  auto db = store::Database::Open(db_).value();
  auto count = [&](const std::string& sql) {
    auto s = db->Prepare(sql).value();
    s.Step().value();
    return s.ColumnInt(0);
  };
  EXPECT_EQ(count("SELECT COUNT(*) FROM answers"), answers_seen);
  EXPECT_EQ(count("SELECT COUNT(*) FROM participants"), static_cast<std::int64_t>(runs.size()));
  EXPECT_EQ(count("SELECT COUNT(*) FROM participants WHERE status = 'completed'"),
            static_cast<std::int64_t>(runs.size()));
  auto integrity = db->Prepare("PRAGMA integrity_check").value();
  ASSERT_TRUE(integrity.Step().value());
  EXPECT_EQ(integrity.ColumnText(0), "ok");
  std::cout << "[ crash ] " << kills << " SIGKILLs, " << runs.size() << " participants, "
            << answers_seen << " acknowledged answers checked\n";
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
  for (const auto& [step, kind] : run.acknowledged) acknowledged.insert(step);
  for (const auto& [step, owner] : AnsweredSteps()) stored.insert(step);
  EXPECT_EQ(stored, acknowledged);
  EXPECT_FALSE(acknowledged.empty());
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
