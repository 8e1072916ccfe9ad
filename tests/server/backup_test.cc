// `scalestudy backup` while participants answer: the copy passes integrity_check, carries the
// server secret (0600), and a server started on it serves the participants it holds, their links
// working and their progress where it was at the copy.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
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
    // Copies taken while four more participants answer: from their first answer on, until they
    // are done; at least one copy must hold some of their answers and not all of them.
    options.participants = 4;
    options.concurrency = 2;
    options.seed = 22;
    std::atomic<bool> done{false};
    std::thread answering([&] {
      EXPECT_EQ(bot::RunBots(options, SetFor(protocol)).completed, 4);
      done = true;
    });
    const std::int64_t first_wave = CountRows(db, "answers");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!done && CountRows(db, "answers") == first_wave &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::vector<std::int64_t> copied_answers;
    while (!done && copied_answers.size() < 50) {
      EXPECT_EQ(BackupCommand({"--db", db, "--out", dir + "/copy.sqlite3"}), 0);
      copied_answers.push_back(CountRows(dir + "/copy.sqlite3", "answers"));
    }
    answering.join();
    const std::int64_t all_answers = CountRows(db, "answers");
    EXPECT_TRUE(std::any_of(copied_answers.begin(), copied_answers.end(),
                            [&](std::int64_t n) { return n > first_wave && n < all_answers; }))
        << "no copy was taken while the answers were being written (" << copied_answers.size()
        << " copies)";
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/copy.sqlite3.partial"));
  // The copy and its secret are the owner's only (they hold recruitment ids and free text).
  for (const std::string file : {"/copy.sqlite3", "/copy.sqlite3.secret"}) {
    const auto perms = std::filesystem::status(dir + file).permissions();
    EXPECT_EQ(perms & (std::filesystem::perms::group_all | std::filesystem::perms::others_all),
              std::filesystem::perms::none)
        << file;
  }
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
  auto restored_db = store::Database::Open(db).value();
  auto check = restored_db->Prepare("PRAGMA integrity_check").value();
  ASSERT_TRUE(check.Step().value());
  EXPECT_EQ(check.ColumnText(0), "ok");

  // A copy into a folder that does not exist yet makes the folder.
  EXPECT_EQ(BackupCommand({"--db", db, "--out", dir + "/backups/new/copy.sqlite3"}), 0);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir + "/backups/new/copy.sqlite3"));

  // Refusals name the problem.
  EXPECT_EQ(BackupCommand({"--db", dir + "/none.sqlite3", "--out", dir + "/x.sqlite3"}), 1);
  EXPECT_EQ(BackupCommand({"--db", db, "--out", db}), 1);
  EXPECT_EQ(BackupCommand({"--db", db}), 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace scalestudy::testing
