#include "cli/simulation_experiment.h"

#include <gtest/gtest.h>

#include "learner/example_set.h"

namespace scalestudy {
namespace {

SimulationSpec SmallSpec(int threads) {
  SimulationSpec spec;
  spec.feedback = {{"scale", 0.1}, {"soft_choice", 1.0}};
  spec.algorithms = {learner::QueryStrategy::kInformationGain, learner::QueryStrategy::kMaxRegret,
                     learner::QueryStrategy::kRandom};
  spec.users = 2;
  spec.alphas = {0.5, 1.0};
  spec.iterations = 3;
  spec.sampler.num_samples = 50;
  spec.sampler.thinning = 10;
  spec.sampler.burn_in = 200;
  spec.validation_queries = 5;
  spec.seed = 99;
  spec.threads = threads;
  return spec;
}

TEST(SimulationExperimentTest, SameSeedSameResultWhateverTheThreads) {
  const learner::TrajectorySet set = learner::MakeExampleTrajectorySet(30, 3, 3);
  const SimulationResult one = RunSimulation(set, SmallSpec(1)).value();
  const SimulationResult two = RunSimulation(set, SmallSpec(2)).value();
  const SimulationResult three = RunSimulation(set, SmallSpec(3)).value();
  ASSERT_EQ(one.conditions.size(), 6u);
  for (const auto* other : {&two, &three}) {
    ASSERT_EQ(other->conditions.size(), one.conditions.size());
    for (size_t c = 0; c < one.conditions.size(); ++c) {
      EXPECT_EQ(one.conditions[c].runs, 4);
      for (size_t k = 0; k < one.conditions[c].iterations.size(); ++k) {
        const auto& a = one.conditions[c].iterations[k];
        const auto& b = other->conditions[c].iterations[k];
        EXPECT_EQ(a.alignment.mean, b.alignment.mean);
        EXPECT_EQ(a.alignment.std, b.alignment.std);
        EXPECT_EQ(a.relative_reward.mean, b.relative_reward.mean);
        EXPECT_EQ(a.log_likelihood.mean, b.log_likelihood.mean);
      }
    }
  }
  // Conditions are paired: at k = 0 every condition sees the same prior draws... of its own
  // chain, but the same users, so the k = 0 validation log-likelihood spread is comparable.
  EXPECT_EQ(one.conditions[0].iterations.size(), 4u);
}

TEST(SimulationExperimentTest, RejectsBadSpecs) {
  const learner::TrajectorySet set = learner::MakeExampleTrajectorySet(10, 2, 3);
  SimulationSpec spec = SmallSpec(1);
  spec.alphas = {0.0};
  EXPECT_FALSE(RunSimulation(set, spec).ok());
  spec = SmallSpec(1);
  spec.feedback = {{"scale", 0.3}};
  auto result = RunSimulation(set, spec);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.status().message().find("epsilon"), std::string::npos);
  spec = SmallSpec(1);
  spec.users = 0;
  EXPECT_FALSE(RunSimulation(set, spec).ok());
}

// The learner's sigma: the users' by default, a fixed other one (--learner-sigma), or learned
// (--learn-sigma): reported per iteration, and a wrong fixed sigma scores the validation answers
// worse than the learned one (users at sigma 0.4, learner fixed at 0.05).
TEST(SimulationExperimentTest, TheLearnersSigmaIsFixedOrLearned) {
  const learner::TrajectorySet set = learner::MakeExampleTrajectorySet(30, 3, 3);
  SimulationSpec spec = SmallSpec(2);
  spec.feedback = {{"scale", 0.1}};
  spec.algorithms = {learner::QueryStrategy::kRandom};
  spec.iterations = 12;
  spec.validation_queries = 10;
  spec.sigma = 0.4;
  const SimulationResult same = RunSimulation(set, spec).value();
  EXPECT_EQ(same.conditions[0].iterations[12].sigma.mean, 0.4);
  spec.learner_sigma = 0.05;
  const SimulationResult wrong = RunSimulation(set, spec).value();
  EXPECT_EQ(wrong.conditions[0].iterations[12].sigma.mean, 0.05);
  spec.learner_sigma.reset();
  spec.learned_sigma = learner::SigmaPrior{0.05, 1.0};
  const SimulationResult learned = RunSimulation(set, spec).value();
  const auto& last = learned.conditions[0].iterations[12];
  EXPECT_GT(last.sigma.mean, 0.1);
  EXPECT_LT(last.sigma.mean, 1.0);
  EXPECT_GT(last.sigma.std, 0.0);  // one posterior mean per run
  EXPECT_GT(last.log_likelihood.mean, wrong.conditions[0].iterations[12].log_likelihood.mean);
  spec.learner_sigma = 0.3;  // both: refused, naming the option
  auto both = RunSimulation(set, spec);
  ASSERT_FALSE(both.ok());
  EXPECT_EQ(both.status().field(), "learn-sigma");
  spec.learner_sigma.reset();
  spec.learned_sigma = learner::SigmaPrior{0.5, 0.1};
  EXPECT_EQ(RunSimulation(set, spec).status().field(), "learn-sigma");
}

}  // namespace
}  // namespace scalestudy
