#include "study/step_plan.h"

#include <algorithm>
#include <numeric>

namespace scalestudy::study {
long long NumBlockOrders(const Protocol& protocol) {
  if (!protocol.randomize_block_order) return 1;
  long long orders = 1;
  for (size_t k = 2; k <= protocol.blocks.size(); ++k) orders *= static_cast<long long>(k);
  return orders;
}

std::vector<int> BlockOrder(const Protocol& protocol, long long slot) {
  const int n = static_cast<int>(protocol.blocks.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  if (!protocol.randomize_block_order) return order;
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
