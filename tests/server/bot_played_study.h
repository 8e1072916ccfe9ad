// A study played by bots, for the end-to-end tests: a shipped protocol (changed by the test if it
// likes) served on a fresh database in a temporary folder, then answered by bots of the paper's
// user model through the HTTP API. The server keeps running for the test's own requests.
#ifndef TESTS_SERVER_BOT_PLAYED_STUDY_H_
#define TESTS_SERVER_BOT_PLAYED_STUDY_H_

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "analysis/study_measures.h"
#include "bot/study_bot.h"
#include "study/study_learner.h"
#include "test_server.h"

namespace scalestudy::testing {

struct BotPlayedStudy {
  // `participants` bots (answer noise 0.35, `seed`, two at a time) through the shipped protocol
  // `name` with the light sampler (UseLightSampler), whose JSON `edit` may change first.
  // `completed` says how many finished.
  BotPlayedStudy(const std::string& name, int participants, std::uint64_t seed,
                 const std::function<void(nlohmann::json&)>& edit = nullptr)
      : dir(TempDir(name)), db_path(dir + "/study.sqlite3") {
    nlohmann::json text = ProtocolServedFrom(name, dir);
    UseLightSampler(text);
    if (edit) edit(text);
    protocol = study::ParseProtocol(text.dump(), name + ".json").value();
    server = std::make_unique<TestServer>(protocol, db_path, dir);
    bot::BotOptions options{server->url(), protocol.study_id, participants, 2, seed};
    options.sigma = 0.35;
    completed = bot::RunBots(options, SetFor(protocol)).completed;
  }
  ~BotPlayedStudy() {
    server.reset();
    std::filesystem::remove_all(dir);
  }

  std::string dir, db_path;
  study::Protocol protocol;
  std::unique_ptr<TestServer> server;
  int completed = 0;
};

// The analysis' two sources of a posterior agree: every participant's validation
// log-likelihoods from the stored final samples equal those of replaying the stored answers, to
// 1e-9, and are finite. Returns how many were compared.
inline int ExpectStoredPosteriorsReplay(store::Database& db, const study::Protocol& protocol) {
  auto learner = study::StudyLearner::Create(protocol, SetFor(protocol)).value();
  const auto stored = analysis::MeasureStudy(db, protocol, *learner,
                                             analysis::PosteriorSource::kStoredOrReplay, false)
                          .value();
  const auto replayed =
      analysis::MeasureStudy(db, protocol, *learner, analysis::PosteriorSource::kReplay, false)
          .value();
  EXPECT_EQ(stored.size(), replayed.size());
  int compared = 0;
  for (size_t i = 0; i < std::min(stored.size(), replayed.size()); ++i)
    for (const auto& [block, log_likelihood] : stored[i].validation_log_likelihood) {
      EXPECT_TRUE(std::isfinite(log_likelihood)) << "participant " << i << ", " << block;
      EXPECT_NEAR(log_likelihood, replayed[i].validation_log_likelihood.at(block), 1e-9)
          << "participant " << i << ", " << block;
      ++compared;
    }
  return compared;
}

}  // namespace scalestudy::testing

#endif  // TESTS_SERVER_BOT_PLAYED_STUDY_H_
