#include "study/step_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "shipped_protocol_path.h"
#include "study/steps/step_type.h"

namespace scalestudy::study {
namespace {

using scalestudy::testing::ShippedProtocolPath;

TEST(StepPlanTest, DemoSequenceIsWhatTheProtocolDefines) {
  const Protocol p = LoadProtocol(ShippedProtocolPath("demo_driver.json")).value();
  const auto steps = PlanSteps(p, {0, 1, 2});
  // consent, instructions, quiz, 5 queries + rating, 5 queries + rating, 5 validation queries
  // with an attention check after the third, post-survey, complete (no preference form in the
  // demo).
  ASSERT_EQ(steps.size(), 2u + 1 + 6 + 6 + 6 + 1 + 1);
  EXPECT_EQ(steps[0].kind, StepKind("consent"));
  EXPECT_EQ(steps[1].kind, StepKind("instructions"));
  EXPECT_EQ(steps[2].kind, StepKind("quiz"));
  for (int q = 0; q < 5; ++q) {
    EXPECT_EQ(steps[3 + q].kind, StepKind("query"));
    EXPECT_EQ(steps[3 + q].block_position.value(), 0);
    EXPECT_EQ(steps[3 + q].query_index.value(), q);
  }
  EXPECT_EQ(steps[8].kind, StepKind("rating"));
  EXPECT_EQ(steps[14].kind, StepKind("rating"));
  EXPECT_EQ(steps[15].block_index.value(), 2);  // validation: no rating after it
  EXPECT_EQ(steps[18].kind, StepKind("attention_check"));
  EXPECT_EQ(steps[18].block_position.value(), 2);
  EXPECT_EQ(steps[18].check_index, 0);
  EXPECT_EQ(steps[18].query_index.value(), 3);  // after 3 queries
  EXPECT_EQ(steps[19].kind, StepKind("query"));
  EXPECT_EQ(steps[19].query_index.value(), 3);
  EXPECT_EQ(steps[21].kind, StepKind("survey"));
  EXPECT_EQ(steps.back().kind, StepKind("complete"));
  // Reordered blocks move their queries and ratings with them.
  const auto reordered = PlanSteps(p, {2, 0, 1});
  EXPECT_EQ(reordered[3].block_index.value(), 2);
  EXPECT_EQ(reordered[9].block_index.value(), 0);  // after the 5 validation queries and the check
  EXPECT_EQ(reordered[9].kind, StepKind("query"));
}

TEST(StepPlanTest, FetchExperimentOneHasFortyQueriesThreeRatingsAndAForm) {
  const Protocol p = LoadProtocol(ShippedProtocolPath("fetch_experiment1.json")).value();
  const auto steps = PlanSteps(p, BlockOrder(p, 5));
  std::map<StepKind, int> counts;
  for (const auto& s : steps) ++counts[s.kind];
  EXPECT_EQ(counts[StepKind("query")], 40);
  EXPECT_EQ(counts[StepKind("rating")], 3);
  EXPECT_EQ(counts[StepKind("form")], 1);
  EXPECT_EQ(counts[StepKind("survey")], 1);
}

TEST(StepPlanTest, BlockOrdersAreCompletelyCounterbalanced) {
  Protocol p = LoadProtocol(ShippedProtocolPath("fetch_experiment1.json")).value();  // 4 blocks
  ASSERT_EQ(NumBlockOrders(p), 24);
  std::set<std::vector<int>> orders;
  std::map<std::pair<int, int>, int> block_at_position;
  for (long long slot = 0; slot < 48; ++slot) {
    const auto order = BlockOrder(p, slot);
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_EQ(sorted, (std::vector<int>{0, 1, 2, 3}));  // a permutation
    orders.insert(order);
    for (int position = 0; position < 4; ++position)
      ++block_at_position[{position, order[position]}];
    EXPECT_EQ(order, BlockOrder(p, slot + 24));  // periodic
  }
  EXPECT_EQ(orders.size(), 24u);  // every order appears
  for (const auto& [key, n] : block_at_position) EXPECT_EQ(n, 12) << key.first << "," << key.second;
  EXPECT_EQ(BlockOrder(p, 0), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(BlockOrder(p, 23), (std::vector<int>{3, 2, 1, 0}));
  p.randomize_block_order = false;
  EXPECT_EQ(NumBlockOrders(p), 1);
  EXPECT_EQ(BlockOrder(p, 7), (std::vector<int>{0, 1, 2, 3}));
}

// Conditions: slot s is in condition s mod 2 and gets order s div 2 of its condition's blocks, so
// over 8 slots every (condition, order) pair appears twice.
TEST(StepPlanTest, ConditionsAlternateAndOrdersAreBalancedWithinEach) {
  Protocol p = LoadProtocol(ShippedProtocolPath("fetch_between_subjects.json")).value();
  ASSERT_EQ(p.conditions.size(), 2u);
  EXPECT_EQ(NumConditions(p), 2);
  EXPECT_EQ(NumBlockOrders(p, 0), 2);
  EXPECT_EQ(NumBlockOrders(p, 1), 2);
  std::map<std::pair<int, std::vector<int>>, int> seen;
  for (long long slot = 0; slot < 8; ++slot) {
    const int condition = ConditionOfSlot(p, slot);
    EXPECT_EQ(condition, slot % 2);
    const std::vector<int> order = BlockOrder(p, slot);
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, p.conditions[static_cast<size_t>(condition)].blocks);
    ++seen[{condition, order}];
  }
  EXPECT_EQ(seen.size(), 4u);
  for (const auto& [key, n] : seen) EXPECT_EQ(n, 2);
  EXPECT_EQ(BlockOrder(p, 0), (std::vector<int>{0, 2}));  // scale_information, validation
  EXPECT_EQ(BlockOrder(p, 2), (std::vector<int>{2, 0}));
  EXPECT_EQ(BlockOrder(p, 1), (std::vector<int>{1, 2}));
  p.randomize_block_order = false;
  EXPECT_EQ(BlockOrder(p, 3), (std::vector<int>{1, 2}));
  EXPECT_EQ(NumConditions(LoadProtocol(ShippedProtocolPath("demo_driver.json")).value()), 1);
}

// A block that continues from another's posterior comes after it in every order: the balanced
// orders are exactly the permutations that keep each prior first (counted by brute force), each
// equally often.
TEST(StepPlanTest, BalancedOrdersKeepEveryPriorBlockFirst) {
  Protocol p = LoadProtocol(ShippedProtocolPath("fetch_experiment1.json")).value();  // 4 blocks
  p.blocks[2].prior_index = 0;
  p.blocks[3].prior_index = 2;  // a chain 0 -> 2 -> 3
  std::vector<int> order = {0, 1, 2, 3};
  long long expected = 0;
  do {
    const auto at = [&](int b) { return std::find(order.begin(), order.end(), b) - order.begin(); };
    expected += at(0) < at(2) && at(2) < at(3);
  } while (std::next_permutation(order.begin(), order.end()));
  ASSERT_EQ(expected, 4);
  ASSERT_EQ(NumBlockOrders(p), expected);
  std::map<std::vector<int>, int> seen;
  for (long long slot = 0; slot < 4 * expected; ++slot) {
    const std::vector<int> o = BlockOrder(p, slot);
    const auto at = [&](int b) { return std::find(o.begin(), o.end(), b) - o.begin(); };
    EXPECT_LT(at(0), at(2));
    EXPECT_LT(at(2), at(3));
    ++seen[o];
  }
  EXPECT_EQ(seen.size(), 4u);
  for (const auto& [o, n] : seen) EXPECT_EQ(n, 4);
  p.blocks[0].prior_index = 3;  // a cycle: no order
  EXPECT_EQ(NumBlockOrders(p), 0);
}

// Attention checks count among the block's questions as the participant sees them: query k is
// shown after the checks placed before it, a check after its queries and the earlier checks.
TEST(StepPlanTest, AttentionChecksTakeTheirPlaceAmongTheBlocksQuestions) {
  Protocol p = LoadProtocol(ShippedProtocolPath("demo_driver.json")).value();
  Block& block = p.blocks[0];
  block.attention_checks = {{1, "d001", "d001", AttentionExpectation::kEqual},
                            {5, "d002", "d003", AttentionExpectation::kA},
                            {1, "d004", "d004", AttentionExpectation::kEqual}};
  const auto steps = PlanSteps(p, {0, 1, 2});
  std::vector<std::pair<StepKind, int>> block0;  // kind, shown position
  for (const auto& s : steps)
    if (s.block_position.value() == 0 && s.kind != StepKind("rating"))
      block0.emplace_back(s.kind, ShownPosition(p, s));
  const auto q = StepKind("query"), c = StepKind("attention_check");
  EXPECT_EQ(block0, (std::vector<std::pair<StepKind, int>>{
                        {q, 0}, {c, 1}, {c, 2}, {q, 3}, {q, 4}, {q, 5}, {q, 6}, {c, 7}}));
  EXPECT_EQ(ShownQuestions(p, BlockIndex(0)), 8);
  // The checks' order within one place is the protocol's.
  EXPECT_EQ(steps[4].check_index, 0);
  EXPECT_EQ(steps[5].check_index, 2);
}

// The words databases already hold (steps.kind) keep their step types.
TEST(StepKindTest, TheStoredWordsKeepTheirStepTypes) {
  for (const char* name : {"consent", "instructions", "quiz", "form", "query", "attention_check",
                           "practice", "rating", "survey", "complete"}) {
    const auto kind = ParseStepKind(name);
    ASSERT_TRUE(kind.ok()) << name;
    ASSERT_NE(FindStepType(*kind), nullptr) << name;
    EXPECT_EQ(ToString(FindStepType(*kind)->kind()), name);
  }
}

}  // namespace
}  // namespace scalestudy::study
