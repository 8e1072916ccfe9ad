// A study run can be reproduced: with a study seed (the protocol's "seed" or serve --seed), the
// same answers give the same queries on another server and database, while tokens stay random.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "bot/study_bot.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

// Every query a run served, in order: participant, block position, index, role, pair and score.
std::vector<std::string> QuerySequence(const std::string& db_path) {
  auto db = store::Database::Open(db_path).value();
  auto s = db->Prepare(
                 "SELECT p.counterbalance_slot, q.block_position, q.query_index, q.role, "
                 "q.trajectory_a, q.trajectory_b, q.score FROM queries q "
                 "JOIN steps s ON s.id = q.step_id JOIN participants p ON p.id = s.participant_id "
                 "ORDER BY p.counterbalance_slot, q.block_position, q.query_index")
               .value();
  std::vector<std::string> rows;
  while (s.Step().value()) {
    std::string row;
    for (int c = 0; c < 6; ++c) row += s.ColumnText(c) + " ";
    row += s.ColumnText(6);  // the score as stored: identical computations give identical text
    rows.push_back(row);
  }
  return rows;
}

std::vector<std::string> Tokens(const std::string& db_path) {
  auto db = store::Database::Open(db_path).value();
  auto s = db->Prepare("SELECT token_sha256 FROM participants ORDER BY id").value();
  std::vector<std::string> tokens;
  while (s.Step().value()) tokens.push_back(s.ColumnText(0));
  return tokens;
}

constexpr int kQueriesPerBlock = 3;

class ReproducibilityTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = TempDir("reproducibility"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Serves the demo study (three queries per block, for speed) on a new database and plays
  // `participants` bots (one at a time, so that registration order is the bots' order; each has
  // its own block order) with the same bot seed.
  std::string Run(const std::string& name, std::optional<std::uint64_t> protocol_seed,
                  std::optional<std::uint64_t> serve_seed, int participants = 1) {
    study::Protocol protocol = WithLightSampler(ShippedProtocol("demo_driver"));
    protocol.seed = protocol_seed;
    for (auto& block : protocol.blocks) block.queries = kQueriesPerBlock;
    const std::string db = dir_ + "/" + name + ".sqlite3";
    TestServerOptions options;
    options.seed = serve_seed;
    TestServer server(protocol, db, dir_, options);
    bot::BotOptions bots;
    bots.url = server.url();
    bots.study = protocol.study_id;
    bots.participants = participants;
    bots.seed = 11;
    const bot::BotReport report = bot::RunBots(bots, SetFor(protocol));
    EXPECT_EQ(report.completed, participants) << name;
    return db;
  }

  std::string dir_;
};

TEST_F(ReproducibilityTest, TheSameSeedAndAnswersGiveTheSameQueries) {
  const std::string first = Run("first", 2021, std::nullopt, 2);
  const std::string second = Run("second", 2021, std::nullopt, 2);
  const auto queries = QuerySequence(first);
  ASSERT_EQ(queries.size(), 2u * 3u * kQueriesPerBlock);  // two participants, three blocks
  EXPECT_EQ(QuerySequence(second), queries);
  // The links are not derived from the seed: a second run's tokens are new.
  const auto tokens = Tokens(first), other_tokens = Tokens(second);
  ASSERT_EQ(tokens.size(), 2u);
  for (size_t i = 0; i < tokens.size(); ++i) EXPECT_NE(tokens[i], other_tokens[i]);

  // serve --seed replaces the protocol's seed (the first participant's queries come first).
  const std::vector<std::string> first_participant(queries.begin(),
                                                   queries.begin() + 3 * kQueriesPerBlock);
  EXPECT_EQ(QuerySequence(Run("serve_seed", 7, 2021)), first_participant);
  EXPECT_NE(QuerySequence(Run("other_seed", 2022, std::nullopt)), first_participant);
}

TEST_F(ReproducibilityTest, WithoutASeedEveryRunDrawsItsOwn) {
  EXPECT_NE(QuerySequence(Run("first", std::nullopt, std::nullopt)),
            QuerySequence(Run("second", std::nullopt, std::nullopt)));
}

}  // namespace
}  // namespace scalestudy::testing
