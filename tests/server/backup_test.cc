// `scalestudy backup` while participants answer: the copy passes integrity_check, carries the
// server secret (0600), and a server started on it serves the participants it holds, their links
// working and their progress where it was at the copy.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "bot/study_bot.h"
#include "cli/commands.h"
#include "study/server_secret.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

TEST(BackupTest, AnOnlineCopyRestoresAndServes) {
  const std::string dir = TempDir("backup"), db = dir + "/study.sqlite3";
  const study::Protocol protocol = WithLightSampler(ShippedProtocol("demo_driver"));
  const std::string secret = study::LoadOrCreateSecret(db + ".secret").value();
  std::vector<bot::BotRun> before;
  {
    TestServer server(protocol, db, dir, secret);
    bot::BotOptions options{server.url(), protocol.study_id, 3, 3, 21};
    const auto report = bot::RunBots(options, SetFor(protocol));
    ASSERT_EQ(report.completed, 3);
    before = report.runs;
    // Copies taken while four more participants answer.
    options.participants = 4;
    options.concurrency = 2;
    options.seed = 22;
    std::thread answering([&] { EXPECT_EQ(bot::RunBots(options, SetFor(protocol)).completed, 4); });
    for (int i = 0; i < 3; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(150));
      EXPECT_EQ(BackupCommand({"--db", db, "--out", dir + "/copy.sqlite3"}), 0);
    }
    answering.join();
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/copy.sqlite3.partial"));
  const auto perms = std::filesystem::status(dir + "/copy.sqlite3.secret").permissions();
  EXPECT_EQ(perms & (std::filesystem::perms::group_all | std::filesystem::perms::others_all),
            std::filesystem::perms::none);
  const std::int64_t copied = CountRows(dir + "/copy.sqlite3", "answers");
  EXPECT_GE(copied, 3 * 15);
  EXPECT_LE(copied, CountRows(db, "answers"));

  // Restore: the copy alone (the original moved away) with its secret.
  std::filesystem::rename(db, dir + "/original.sqlite3");
  std::filesystem::rename(dir + "/copy.sqlite3", db);
  const std::string restored_secret =
      study::LoadOrCreateSecret(dir + "/copy.sqlite3.secret").value();
  EXPECT_EQ(restored_secret, secret);
  TestServer restored(protocol, db, dir, restored_secret);
  httplib::Client client(restored.url());
  for (const auto& run : before) {
    auto r = client.Get("/api/participants/" + run.token + "/step");
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(json::parse(r->body)["kind"], "complete");
  }
  bot::BotOptions more{restored.url(), protocol.study_id, 2, 2, 23};
  EXPECT_EQ(bot::RunBots(more, SetFor(protocol)).completed, 2);
  auto check = store::Database::Open(db).value()->Prepare("PRAGMA integrity_check").value();
  ASSERT_TRUE(check.Step().value());
  EXPECT_EQ(check.ColumnText(0), "ok");

  // Refusals name the problem.
  EXPECT_EQ(BackupCommand({"--db", dir + "/none.sqlite3", "--out", dir + "/x.sqlite3"}), 1);
  EXPECT_EQ(BackupCommand({"--db", db, "--out", db}), 1);
  EXPECT_EQ(BackupCommand({"--db", db}), 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace scalestudy::testing
