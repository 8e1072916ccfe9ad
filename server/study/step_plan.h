// The sequence of steps a protocol defines for one participant, and the balanced block orders.
#ifndef SERVER_STUDY_STEP_PLAN_H_
#define SERVER_STUDY_STEP_PLAN_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "study/block_indices.h"
#include "study/protocol.h"
#include "vocabulary/step_kind.h"

namespace scalestudy::study {

struct PlannedStep {
  StepKind kind;
  BlockPosition block_position{};  // query and rating steps: position in the participant's order
  BlockIndex block_index{};        // ... and the protocol's index of that block
  // Queries: 0 .. queries - 1; attention checks: the queries before; practice: 0.
  QueryIndex query_index{};
  int check_index = -1;  // attention checks: the index in the block's attention_checks
};

// The block's questions in the order shown (its queries and attention checks: each kind's
// kInBlock steps), the block at `at` of the participant's order being the protocol's `index`.
std::vector<PlannedStep> BlockQuestions(const Protocol& protocol, BlockPosition at,
                                        BlockIndex index);
// Where the question `step` is among its block's questions (BlockQuestions), from 0 (a step shown
// before them, a practice question: 0); how many questions the block shows; and the question
// shown after `step` in its block, if any.
int ShownPosition(const Protocol& protocol, const PlannedStep& step);
int ShownQuestions(const Protocol& protocol, BlockIndex block);
std::optional<PlannedStep> NextQuestion(const Protocol& protocol, const PlannedStep& step);

// Counterbalancing. Participants get successive slots 0, 1, 2, ... at registration. Slot s is in
// condition s mod C (C = the protocol's conditions, 1 without), and gets the block order number
// s div C of its condition's blocks: every condition equally often, and within each every order
// equally often (complete counterbalancing).
int NumConditions(const Protocol& protocol);                    // >= 1
int ConditionOfSlot(const Protocol& protocol, long long slot);  // index into protocol.conditions

// How many block orders there are: n! for n blocks when the order is balanced (every
// permutation), 1 when it is fixed. With blocks that continue from a prior block, only the
// permutations that put every prior block before its block count (0 for a cycle). Of every block
// (the cycle check), or of one condition's blocks.
long long NumBlockOrders(const Protocol& protocol);
long long NumBlockOrders(const Protocol& protocol, int condition);

// A balanced order with priors enumerates its permutations: at most this many blocks.
inline constexpr size_t kMaxBlocksWithPriors = 8;

// The block order of counterbalancing slot `slot` (>= 0): the (allowed) permutations of its
// condition's block indices in lexicographic order, number (slot div C) mod NumBlockOrders; a
// fixed order is the protocol's (of the condition's blocks).
std::vector<int> BlockOrder(const Protocol& protocol, long long slot);

// The participant's plan: what each registered step kind places (StepType::Plan) at the study's
// opening, then per block in `block_order` before, among and after its questions, then at the
// closing. With the kinds of today: consent, instructions, quiz (if the protocol has one),
// preference form (if any), then per block its practice question (if any), its queries with its
// attention checks among them (each after its after_query-th query) and, after a learning block,
// the rating of the learned optimum; the post-survey (if any); complete.
std::vector<PlannedStep> PlanSteps(const Protocol& protocol, const std::vector<int>& block_order);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STEP_PLAN_H_
