#include "study/step_plan.h"

#include <algorithm>
#include <numeric>

namespace scalestudy::study {
namespace {

bool HasPriors(const Protocol& protocol) {
  return std::any_of(protocol.blocks.begin(), protocol.blocks.end(),
                     [](const Block& b) { return b.prior_index >= 0; });
}

// Whether `order` puts every block's prior block before it.
bool RespectsPriors(const Protocol& protocol, const std::vector<int>& order) {
  std::vector<int> position(order.size());
  for (size_t k = 0; k < order.size(); ++k)
    position[static_cast<size_t>(order[k])] = static_cast<int>(k);
  for (size_t b = 0; b < protocol.blocks.size(); ++b) {
    const int prior = protocol.blocks[b].prior_index;
    if (prior >= 0 && position[static_cast<size_t>(prior)] > position[b]) return false;
  }
  return true;
}

// The allowed permutations in lexicographic order (priors; at most kMaxBlocksWithPriors blocks).
std::vector<std::vector<int>> AllowedOrders(const Protocol& protocol) {
  std::vector<int> order(protocol.blocks.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<std::vector<int>> allowed;
  if (protocol.blocks.size() > kMaxBlocksWithPriors) return allowed;
  do {
    if (RespectsPriors(protocol, order)) allowed.push_back(order);
  } while (std::next_permutation(order.begin(), order.end()));
  return allowed;
}

}  // namespace

long long NumBlockOrders(const Protocol& protocol) {
  if (!protocol.randomize_block_order) return 1;
  if (HasPriors(protocol)) return static_cast<long long>(AllowedOrders(protocol).size());
  long long orders = 1;
  for (size_t k = 2; k <= protocol.blocks.size(); ++k) orders *= static_cast<long long>(k);
  return orders;
}

std::vector<int> BlockOrder(const Protocol& protocol, long long slot) {
  const int n = static_cast<int>(protocol.blocks.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  if (!protocol.randomize_block_order) return order;
  if (HasPriors(protocol)) {
    const std::vector<std::vector<int>> allowed = AllowedOrders(protocol);
    return allowed[static_cast<size_t>(slot % static_cast<long long>(allowed.size()))];
  }
  // The (slot mod n!)-th permutation in lexicographic order, by the factorial number system.
  long long index = slot % NumBlockOrders(protocol);
  std::vector<int> remaining = order;
  long long block_size = NumBlockOrders(protocol);
  for (int i = 0; i < n; ++i) {
    block_size /= (n - i);
    const long long pick = index / block_size;
    index %= block_size;
    order[i] = remaining[static_cast<size_t>(pick)];
    remaining.erase(remaining.begin() + pick);
  }
  return order;
}

int ShownPosition(const Protocol& protocol, const PlannedStep& step) {
  const Block& block = protocol.blocks[step.block_index];
  int position = step.query_index;  // the queries before it
  for (int c = 0; c < static_cast<int>(block.attention_checks.size()); ++c) {
    const int after = block.attention_checks[c].after_query;
    const bool before =
        step.kind == StepKind::kAttentionCheck
            ? after < step.query_index || (after == step.query_index && c < step.check_index)
            : after <= step.query_index;
    position += before;
  }
  return position;
}

std::optional<PlannedStep> NextQuestion(const Protocol& protocol, const PlannedStep& step) {
  const Block& block = protocol.blocks[step.block_index];
  // A check placed after `queries` queries, later in the protocol's list than `after_check`.
  auto check_after = [&](int queries, int after_check) -> std::optional<PlannedStep> {
    for (int c = after_check + 1; c < static_cast<int>(block.attention_checks.size()); ++c)
      if (block.attention_checks[c].after_query == queries)
        return PlannedStep{StepKind::kAttentionCheck, step.block_position, step.block_index,
                           queries, c};
    return std::nullopt;
  };
  const int queries_before =
      step.kind == StepKind::kAttentionCheck ? step.query_index : step.query_index + 1;
  if (auto check = check_after(queries_before,
                               step.kind == StepKind::kAttentionCheck ? step.check_index : -1))
    return check;
  if (queries_before < block.queries)
    return PlannedStep{StepKind::kQuery, step.block_position, step.block_index, queries_before};
  return std::nullopt;
}

int ShownQuestions(const Block& block) {
  return block.queries + static_cast<int>(block.attention_checks.size());
}

std::vector<PlannedStep> PlanSteps(const Protocol& protocol, const std::vector<int>& block_order) {
  std::vector<PlannedStep> steps = {{StepKind::kConsent}, {StepKind::kInstructions}};
  if (!protocol.quiz.empty()) steps.push_back({StepKind::kQuiz});
  if (!protocol.preference_form.empty()) steps.push_back({StepKind::kForm});
  for (int position = 0; position < static_cast<int>(block_order.size()); ++position) {
    const int index = block_order[position];
    const Block& block = protocol.blocks[index];
    for (int q = 0; q < block.queries; ++q) {
      steps.push_back({StepKind::kQuery, position, index, q});
      for (int c = 0; c < static_cast<int>(block.attention_checks.size()); ++c)
        if (block.attention_checks[c].after_query == q + 1)
          steps.push_back({StepKind::kAttentionCheck, position, index, q + 1, c});
    }
    if (block.role == BlockRole::kLearning) steps.push_back({StepKind::kRating, position, index});
  }
  if (!protocol.post_survey.empty()) steps.push_back({StepKind::kSurvey});
  steps.push_back({StepKind::kComplete});
  return steps;
}

}  // namespace scalestudy::study
