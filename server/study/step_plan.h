// The sequence of steps a protocol defines for one participant, and the balanced block orders.
#ifndef SERVER_STUDY_STEP_PLAN_H_
#define SERVER_STUDY_STEP_PLAN_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "study/protocol.h"
#include "study/vocabulary.h"

namespace scalestudy::study {

struct PlannedStep {
  StepKind kind;
  int block_position = -1;  // query and rating steps: position in the participant's block order
  int block_index = -1;     // ... and the protocol's index of that block
  int query_index = -1;     // query steps: 0 .. queries - 1 within the block
  int check_index = -1;     // attention checks: the index in the block's attention_checks
};

// Where a query or attention check is among its block's questions as the participant sees them
// (both count), from 0; and how many questions the block shows.
int ShownPosition(const Protocol& protocol, const PlannedStep& step);
int ShownQuestions(const Block& block);
// The question (query or attention check) shown after `step` in its block, if any.
std::optional<PlannedStep> NextQuestion(const Protocol& protocol, const PlannedStep& step);

// How many block orders the study counterbalances over: blocks! when the order is balanced
// (every permutation), 1 when it is fixed. With blocks that continue from a prior block, only
// the permutations that put every prior block before its block count (0 for a cycle).
long long NumBlockOrders(const Protocol& protocol);

// A balanced order with priors enumerates its permutations: at most this many blocks.
inline constexpr size_t kMaxBlocksWithPriors = 8;

// The block order of counterbalancing slot `slot` (>= 0): the (allowed) permutations of the block
// indices in lexicographic order, slot mod NumBlockOrders. Assigning slots 0, 1, 2, ... to
// successive participants gives every order equally often (complete counterbalancing); a fixed
// order is the protocol's.
std::vector<int> BlockOrder(const Protocol& protocol, long long slot);

// consent, instructions, quiz (if the protocol has one), preference form (if any), then per
// block in `block_order`: its queries with its attention checks among them (each after its
// after_query-th query) and, after a learning block, the rating of the learned optimum; the
// post-survey (if any); complete.
std::vector<PlannedStep> PlanSteps(const Protocol& protocol, const std::vector<int>& block_order);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STEP_PLAN_H_
