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

std::vector<PlannedStep> PlanSteps(const Protocol& protocol, const std::vector<int>& block_order) {
  std::vector<PlannedStep> steps = {{StepKind::kConsent}, {StepKind::kInstructions}};
  if (!protocol.quiz.empty()) steps.push_back({StepKind::kQuiz});
  if (!protocol.preference_form.empty()) steps.push_back({StepKind::kForm});
  for (int position = 0; position < static_cast<int>(block_order.size()); ++position) {
    const int index = block_order[position];
    const Block& block = protocol.blocks[index];
    for (int q = 0; q < block.queries; ++q) steps.push_back({StepKind::kQuery, position, index, q});
    if (block.role == BlockRole::kLearning) steps.push_back({StepKind::kRating, position, index});
  }
  if (!protocol.post_survey.empty()) steps.push_back({StepKind::kSurvey});
  steps.push_back({StepKind::kComplete});
  return steps;
}

}  // namespace scalestudy::study
