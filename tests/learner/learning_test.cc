#include <gtest/gtest.h>

#include "learner/example_set.h"
#include "learner/learning_run.h"
#include "learner/metrics.h"

namespace scalestudy::learner {
namespace {

// The paper's core claim in miniature: with d = 4 and sigma = 0.1, 30 information-gain scale
// queries recover w* well.
TEST(LearningTest, InformationGainScaleFeedbackAlignsAfterThirtyAnswers) {
  const TrajectorySet set = MakeExampleTrajectorySet(120, 4, 7);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const auto selector = CreateQuerySelector(QueryStrategy::kInformationGain, set, model);
  LearningRunConfig config;
  config.iterations = 30;
  int aligned = 0;
  const int seeds = 6;
  for (int seed = 0; seed < seeds; ++seed) {
    Rng rng(100 + seed);
    const SimulatedUser user(set, rng.UnitVector(4), 0.25 + 0.75 * rng.Uniform(), 0.1);
    const auto history = RunLearning(set, model, *selector, user, model, {}, config, rng).value();
    ASSERT_EQ(history.size(), 31u);
    EXPECT_EQ(history.back().k, 30);
    if (history.back().alignment > 0.9) ++aligned;
    // Learning helps on average: final alignment beats the prior's.
    EXPECT_GT(history.back().alignment, history.front().alignment - 0.05);
  }
  EXPECT_GE(aligned, seeds - 1) << aligned << " of " << seeds << " runs reached alignment > 0.9";
}

TEST(LearningTest, RunsAreDeterministicForASeed) {
  const TrajectorySet set = MakeExampleTrajectorySet(40, 3, 1);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(1.0), 0.1).value();
  const FeedbackModel validation_model =
      FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const std::vector<Answer> validation = {{0, 1, 12}, {2, 3, 5}};
  for (auto strategy :
       {QueryStrategy::kInformationGain, QueryStrategy::kMaxRegret, QueryStrategy::kRandom}) {
    const auto selector = CreateQuerySelector(strategy, set, model);
    LearningRunConfig config;
    config.iterations = 4;
    Rng seed_rng(5);
    const SimulatedUser user(set, seed_rng.UnitVector(3), 0.5, 0.1);
    Rng a(77), b(77);
    const auto ha =
        RunLearning(set, model, *selector, user, validation_model, validation, config, a).value();
    const auto hb =
        RunLearning(set, model, *selector, user, validation_model, validation, config, b).value();
    for (size_t k = 0; k < ha.size(); ++k) {
      EXPECT_EQ(ha[k].alignment, hb[k].alignment) << ToString(strategy);
      EXPECT_EQ(ha[k].log_likelihood, hb[k].log_likelihood) << ToString(strategy);
      EXPECT_EQ(ha[k].query_score, hb[k].query_score) << ToString(strategy);
    }
  }
}

}  // namespace
}  // namespace scalestudy::learner
