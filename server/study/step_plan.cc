#include "study/step_plan.h"

#include <algorithm>
#include <numeric>

#include "study/steps/step_type.h"

namespace scalestudy::study {
namespace {

// The blocks (sorted indices) that a condition's participants answer; every block without
// conditions.
std::vector<int> BlocksOf(const Protocol& protocol, int condition) {
  if (!protocol.conditions.empty())
    return protocol.conditions[static_cast<size_t>(condition)].blocks;
  std::vector<int> all(protocol.blocks.size());
  std::iota(all.begin(), all.end(), 0);
  return all;
}

bool HasPriors(const Protocol& protocol, const std::vector<int>& blocks) {
  return std::any_of(blocks.begin(), blocks.end(), [&](int b) {
    return protocol.blocks[static_cast<size_t>(b)].prior_index >= 0;
  });
}

// Whether `order` puts every block's prior block before it (a prior outside `order` is not
// allowed by the protocol parser, and does not count here).
bool RespectsPriors(const Protocol& protocol, const std::vector<int>& order) {
  for (size_t k = 0; k < order.size(); ++k) {
    const int prior = protocol.blocks[static_cast<size_t>(order[k])].prior_index;
    if (prior >= 0 && std::find(order.begin() + static_cast<std::ptrdiff_t>(k) + 1, order.end(),
                                prior) != order.end())
      return false;
  }
  return true;
}

// The allowed permutations of `blocks` in lexicographic order (priors; at most
// kMaxBlocksWithPriors blocks).
std::vector<std::vector<int>> AllowedOrders(const Protocol& protocol, std::vector<int> order) {
  std::vector<std::vector<int>> allowed;
  if (order.size() > kMaxBlocksWithPriors) return allowed;
  do {
    if (RespectsPriors(protocol, order)) allowed.push_back(order);
  } while (std::next_permutation(order.begin(), order.end()));
  return allowed;
}

long long NumOrdersOf(const Protocol& protocol, const std::vector<int>& blocks) {
  if (!protocol.randomize_block_order) return 1;
  if (HasPriors(protocol, blocks))
    return static_cast<long long>(AllowedOrders(protocol, blocks).size());
  long long orders = 1;
  for (size_t k = 2; k <= blocks.size(); ++k) orders *= static_cast<long long>(k);
  return orders;
}

// The (slot mod count)-th order of `blocks` (sorted).
std::vector<int> OrderOf(const Protocol& protocol, std::vector<int> blocks, long long slot) {
  if (!protocol.randomize_block_order) return blocks;
  if (HasPriors(protocol, blocks)) {
    const std::vector<std::vector<int>> allowed = AllowedOrders(protocol, blocks);
    return allowed[static_cast<size_t>(slot % static_cast<long long>(allowed.size()))];
  }
  // The (slot mod n!)-th permutation in lexicographic order, by the factorial number system.
  const long long count = NumOrdersOf(protocol, blocks);
  const int n = static_cast<int>(blocks.size());
  long long index = slot % count;
  std::vector<int> remaining = blocks;
  long long block_size = count;
  for (int i = 0; i < n; ++i) {
    block_size /= (n - i);
    const long long pick = index / block_size;
    index %= block_size;
    blocks[static_cast<size_t>(i)] = remaining[static_cast<size_t>(pick)];
    remaining.erase(remaining.begin() + pick);
  }
  return blocks;
}

}  // namespace

int NumConditions(const Protocol& protocol) {
  return std::max<int>(1, static_cast<int>(protocol.conditions.size()));
}

int ConditionOfSlot(const Protocol& protocol, long long slot) {
  return static_cast<int>(slot % NumConditions(protocol));
}

long long NumBlockOrders(const Protocol& protocol) {
  std::vector<int> all(protocol.blocks.size());
  std::iota(all.begin(), all.end(), 0);
  return NumOrdersOf(protocol, all);
}

long long NumBlockOrders(const Protocol& protocol, int condition) {
  return NumOrdersOf(protocol, BlocksOf(protocol, condition));
}

std::vector<int> BlockOrder(const Protocol& protocol, long long slot) {
  const int conditions = NumConditions(protocol);
  return OrderOf(protocol, BlocksOf(protocol, ConditionOfSlot(protocol, slot)), slot / conditions);
}

std::vector<PlannedStep> BlockQuestions(const Protocol& protocol, BlockPosition at,
                                        BlockIndex index) {
  std::vector<PlannedStep> steps;
  for (const StepType* type : StepTypes())
    if (type->place() == PlanPlace::kInBlock) type->Plan({protocol, at, index}, steps);
  // By the queries shown before them; at equal counts, in registration order (step_type.h).
  std::stable_sort(steps.begin(), steps.end(), [](const PlannedStep& x, const PlannedStep& y) {
    return x.query_index.value() < y.query_index.value();
  });
  return steps;
}

namespace {

// Whether `x` and `y` are the same question of a block.
bool SameQuestion(const PlannedStep& x, const PlannedStep& y) {
  return x.kind == y.kind && x.query_index.value() == y.query_index.value() &&
         x.check_index == y.check_index;
}

// Where `step` is in `questions` (BlockQuestions of its block); the size when absent.
size_t PositionIn(const std::vector<PlannedStep>& questions, const PlannedStep& step) {
  return static_cast<size_t>(
      std::find_if(questions.begin(), questions.end(),
                   [&](const PlannedStep& q) { return SameQuestion(q, step); }) -
      questions.begin());
}

}  // namespace

int ShownPosition(const Protocol& protocol, const PlannedStep& step) {
  const std::vector<PlannedStep> questions =
      BlockQuestions(protocol, step.block_position, step.block_index);
  const size_t position = PositionIn(questions, step);
  return position < questions.size() ? static_cast<int>(position) : 0;
}

int ShownQuestions(const Protocol& protocol, BlockIndex block) {
  return static_cast<int>(BlockQuestions(protocol, BlockPosition(0), block).size());
}

std::optional<PlannedStep> NextQuestion(const Protocol& protocol, const PlannedStep& step) {
  const std::vector<PlannedStep> questions =
      BlockQuestions(protocol, step.block_position, step.block_index);
  const size_t next = PositionIn(questions, step) + 1;
  if (next >= questions.size()) return std::nullopt;
  return questions[next];
}

std::vector<PlannedStep> PlanSteps(const Protocol& protocol, const std::vector<int>& block_order) {
  std::vector<PlannedStep> steps;
  auto plan = [&](PlanPlace place, BlockPosition at, BlockIndex index) {
    for (const StepType* type : StepTypes())
      if (type->place() == place) type->Plan({protocol, at, index}, steps);
  };
  plan(PlanPlace::kOpening, {}, {});
  for (int position = 0; position < static_cast<int>(block_order.size()); ++position) {
    const BlockPosition at(position);
    const BlockIndex index(block_order[position]);
    plan(PlanPlace::kBeforeBlock, at, index);
    const std::vector<PlannedStep> questions = BlockQuestions(protocol, at, index);
    steps.insert(steps.end(), questions.begin(), questions.end());
    plan(PlanPlace::kAfterBlock, at, index);
  }
  plan(PlanPlace::kClosing, {}, {});
  return steps;
}

}  // namespace scalestudy::study
