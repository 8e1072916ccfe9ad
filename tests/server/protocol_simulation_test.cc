// `scalestudy simulate --protocol`: the demo protocol (within-subject) and the between-subject
// example played by simulated participants through the server, replicated; the planned tests'
// p-values, power and effect sizes, reproducible for a seed, and the smallest N searched.
#include "cli/protocol_simulation.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

study::Protocol Served(const std::string& name, const std::string& dir) {
  return study::ParseProtocol(ProtocolServedFrom(name, dir).dump(), name + ".json").value();
}

TEST(ProtocolSimulationTest, TheDemoAndTheBetweenSubjectExamplePredictTheirTests) {
  const std::string dir = TempDir("protocol_simulation");
  const study::Protocol demo = Served("demo_driver", dir);
  ProtocolSimulationSpec spec;
  spec.participants = 4;
  spec.replications = 2;
  spec.search_sizes = {6};
  spec.seed = 5;
  int progress_calls = 0;
  const ProtocolSimulationResult result =
      SimulateProtocol(demo, SetFor(demo), spec, [&](int done, int total) {
        EXPECT_EQ(total, 4);
        EXPECT_EQ(done, ++progress_calls);
      }).value();
  EXPECT_EQ(progress_calls, 4);
  ASSERT_EQ(result.sizes.size(), 2u);
  EXPECT_EQ(result.sizes[0].participants, 4);
  EXPECT_EQ(result.sizes[1].participants, 6);
  for (const PredictionAtSize& at : result.sizes) {
    ASSERT_EQ(at.conditions.size(), 2u);  // the two learning blocks
    for (const PredictedCondition& c : at.conditions) {
      EXPECT_LT(c.log_likelihood_mean.mean, 0.0) << c.block_id;
      EXPECT_GT(c.log_likelihood_sd.mean, 0.0) << c.block_id;
      EXPECT_GE(c.rating_mean.mean, 1.0);
      EXPECT_LE(c.rating_mean.mean, 5.0);
    }
    bool log_likelihood_test = false;
    for (const PredictedTest& t : at.tests) {
      EXPECT_EQ(t.design, "within") << t.measure;  // every participant answers every block
      EXPECT_LE(t.p_values.size(), 2u);
      for (double p : t.p_values) {
        EXPECT_GE(p, 0.0);
        EXPECT_LE(p, 1.0);
      }
      EXPECT_GE(t.power, 0.0);
      EXPECT_LE(t.power, 1.0);
      log_likelihood_test |= t.measure == "log_likelihood";
    }
    EXPECT_TRUE(log_likelihood_test);
  }
  EXPECT_EQ(result.smallest_n_for_80_percent_power.size(), result.sizes[0].tests.size());
  // The same seed gives the same simulated studies, whatever the threads.
  spec.search_sizes.clear();
  spec.threads = 1;
  const ProtocolSimulationResult again = SimulateProtocol(demo, SetFor(demo), spec).value();
  ASSERT_EQ(again.sizes[0].tests.size(), result.sizes[0].tests.size());
  for (size_t t = 0; t < again.sizes[0].tests.size(); ++t)
    EXPECT_EQ(again.sizes[0].tests[t].p_values, result.sizes[0].tests[t].p_values);

  // Between subjects: the two learning blocks are compared with Welch's t-test.
  const study::Protocol between = Served("fetch_between_subjects", dir);
  spec.participants = 4;
  spec.replications = 1;
  const ProtocolSimulationResult split = SimulateProtocol(between, SetFor(between), spec).value();
  int welch = 0;
  for (const PredictedTest& t : split.sizes[0].tests) welch += t.design == "between";
  EXPECT_EQ(welch, 2);  // log-likelihood and rating
  // A bad spec names its option.
  spec.participants = 1;
  EXPECT_EQ(SimulateProtocol(demo, SetFor(demo), spec).status().field(), "participants");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace scalestudy::testing
