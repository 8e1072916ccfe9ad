// A block that continues from another block's posterior ("prior": "<block id>"), end to end:
// bots answer a demo protocol whose scale block continues from its soft-choice block, in the
// balanced orders that keep the soft-choice block first. The scale block's first query is the one
// information gain picks from the soft-choice block's stored final posterior, its posterior holds
// the soft-choice answers (a replay without them differs), and the analysis' replays equal the
// stored posteriors.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "admin/dashboard.h"
#include "analysis/study_measures.h"
#include "bot_played_study.h"
#include "store/database.h"
#include "store/study_results.h"
#include "study/steps/step_type.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

TEST(PriorBlockStudyTest, TheScaleBlockContinuesFromTheSoftChoicePosterior) {
  const BotPlayedStudy study("demo_driver", 3, 23,
                             [](json& text) { text["blocks"][0]["prior"] = "soft_information"; });
  const study::Protocol& protocol = study.protocol;
  ASSERT_EQ(protocol.blocks[0].id, "scale_information");
  ASSERT_EQ(protocol.blocks[0].prior_index, 1);  // soft_information
  ASSERT_EQ(study.completed, 3);

  auto learner = study::StudyLearner::Create(protocol, SetFor(protocol)).value();
  auto db = store::Database::Open(study.db_path).value();
  const auto participants =
      store::LoadParticipantResults(*db, protocol.study_id, study::StoredStepKinds()).value();
  ASSERT_EQ(participants.size(), 3u);
  std::set<std::vector<int>> orders;
  for (const store::ParticipantResults& p : participants) {
    const auto& order = p.block_order;
    orders.insert(order);
    const int soft = static_cast<int>(std::find(order.begin(), order.end(), 1) - order.begin());
    const int scale = static_cast<int>(std::find(order.begin(), order.end(), 0) - order.begin());
    ASSERT_LT(soft, scale) << "participant " << p.id;
    // The soft-choice block's final samples, stored with its last answer.
    auto stored = db->Query(
                        "SELECT samples_json FROM posterior_snapshots WHERE participant_id = ? "
                        "AND block_position = ? AND samples_json IS NOT NULL",
                        p.id, soft)
                      .value();
    ASSERT_TRUE(stored.Step().value());
    const learner::Posterior soft_final =
        analysis::ParseStoredSamples(stored.ColumnText(0), SetFor(protocol).dimension()).value();
    // The scale block's first query, as served and stored.
    auto first = db->Query(
                       "SELECT q.trajectory_a, q.trajectory_b FROM queries q JOIN steps s ON "
                       "s.id = q.step_id WHERE s.participant_id = ? AND q.block_position = ? AND "
                       "q.query_index = 0",
                       p.id, scale)
                     .value();
    ASSERT_TRUE(first.Step().value());
    const study::SeedPath scale_path{p.seed, study::BlockPosition(scale)};
    const study::BlockIndex block0(0);
    const learner::Query expected =
        learner->SelectQuery(block0, scale_path, study::QueryIndex(0), soft_final).value();
    EXPECT_EQ(std::minmax(SetFor(protocol).IndexOf(first.ColumnText(0)),
                          SetFor(protocol).IndexOf(first.ColumnText(1))),
              std::minmax(expected.p, expected.q))
        << "participant " << p.id;

    // The scale block's stored final posterior is the replay from the soft-choice posterior
    // (bit for bit: equal means), and not the replay from the prior.
    auto listed = analysis::LearnerAnswers(protocol, p, SetFor(protocol)).value();
    std::vector<std::vector<learner::Answer>> by_position(order.size());
    for (const auto& a : listed) by_position[a.block_position].push_back(a.answer);
    ASSERT_EQ(by_position[soft].size(), 5u);
    const auto start = learner->StartOf(order, scale_path, by_position).value();
    EXPECT_EQ(start.inherited.size(), 5u);
    const learner::Posterior chained =
        learner->Replay(block0, scale_path, by_position[scale], start).value();
    const learner::Posterior alone =
        learner->Replay(block0, scale_path, by_position[scale]).value();
    auto final_scale = db->Query(
                             "SELECT mean_w_json FROM posterior_snapshots WHERE participant_id = "
                             "? AND block_position = ? AND answer_count = 5",
                             p.id, scale)
                           .value();
    ASSERT_TRUE(final_scale.Step().value());
    const json stored_mean = json::parse(final_scale.ColumnText(0));
    const learner::Vector chained_mean = chained.MeanW(), alone_mean = alone.MeanW();
    double difference_alone = 0.0;
    for (int j = 0; j < chained_mean.size(); ++j) {
      EXPECT_DOUBLE_EQ(stored_mean[j].get<double>(), chained_mean[j]);
      difference_alone = std::max(difference_alone, std::abs(alone_mean[j] - chained_mean[j]));
    }
    EXPECT_GT(difference_alone, 1e-3);
  }
  EXPECT_EQ(orders.size(), 3u);  // the 3 allowed orders, one per participant

  // The analysis replays (kReplay) agree with the stored samples, both blocks of all 3.
  EXPECT_EQ(ExpectStoredPosteriorsReplay(*db, protocol), 3 * 2);

  // The dashboard says where the scale block's posterior started.
  admin::Dashboard dashboard(study.server->engine().context());
  const json detail = dashboard.Participant(participants[0].id).value();
  for (const json& block : detail["learning_blocks"])
    EXPECT_EQ(block["prior"],
              block["block_id"] == "scale_information" ? json("soft_information") : json(nullptr));
}

}  // namespace
}  // namespace scalestudy::testing
