// A kind of step (StepKind, vocabulary/vocabulary.h) as one object: what the page is given when
// the step is shown (Payload) and what an answer to it stores (Accept). The engine keeps only the
// generic flow (docs/architecture.md, "Step types"): it finds the step, handles retries and
// conflicts, waits for a learning slot when a step asks for its posterior, and writes the step's
// rows in one transaction with the next step.
//
// Step types are stateless singletons (StepTypeFor); everything they need comes in the context,
// the posterior included: they never see the engine's session cache. Called under the
// participant's lock, from request threads.
#ifndef SERVER_STUDY_STEPS_STEP_TYPE_H_
#define SERVER_STUDY_STEPS_STEP_TYPE_H_

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>

#include "base/status.h"
#include "store/stores.h"
#include "study/session.h"
#include "study/step_plan.h"
#include "study/study_context.h"
#include "vocabulary/vocabulary.h"

namespace scalestudy::study {

// The block posterior a step works with: computed on first call (from the cache, a replay of the
// stored answers, or this request's update) after the request has waited for a learning slot.
using PosteriorSource = std::function<base::StatusOr<const BlockPosterior*>()>;

// Where a step is: the study, the participant and the step's place in their plan.
struct StepContext {
  const StudyContext& study;
  const store::ParticipantRow& participant;
  const PlannedStep& planned;
  // The posterior of `planned`'s block (only for steps whose Learns() is true).
  const PosteriorSource& posterior;
  bool declined = false;  // complete: the participant declined consent
};

// What a step shows: its payload (the step's JSON beside id, kind, index, total) and, for a
// query, the query row stored with it.
struct StepPayload {
  nlohmann::json payload = nlohmann::json::object();
  std::optional<store::QueryRow> query;
};

// An answer's place: the step row being answered and its earlier attempts.
struct AnswerContext : StepContext {
  const store::StepRow& step;
  std::span<const store::QuizAttemptRow> attempts;  // of this step, oldest first
  const std::string& request_sha256;                // of the whole request body
};

// What an accepted answer does, computed before the transaction.
struct StepWrite {
  // The step's own rows, written in the answer's transaction. Null: nothing of its own.
  std::function<base::Status(store::Stores&, std::int64_t step_id)> write;
  // False: the participant stays on this step (a quiz's wrong attempt is stored as `attempt`).
  bool advance = true;
  std::optional<store::QuizAttemptRow> attempt;
  // The participant declined (consent): the next step is the end, and their status "returned".
  bool declined = false;
  // This answer's update of the step's block posterior (learning queries).
  std::optional<BlockPosterior> posterior;
  // Stored by an earlier identical request: reply as then, write nothing.
  bool already_stored = false;
  // Fields the reply carries beside "next" (quiz: {"correct": bool}).
  nlohmann::json reply = nlohmann::json::object();
};

class StepType {
 public:
  virtual ~StepType() = default;

  virtual StepKind kind() const = 0;
  // The kind the page and the API are told; attention checks are shown as queries.
  virtual StepKind shown_as() const { return kind(); }
  // Whether the step needs its block's posterior, when shown or answered at `planned` (then the
  // request waits for a learning slot first: fifo_gate.h).
  virtual bool Learns(const Protocol&, const PlannedStep&) const { return false; }

  // The payload of the step at `context.planned`. An error is the server's (kInternal or
  // kUnavailable), never the participant's.
  virtual base::StatusOr<StepPayload> Payload(const StepContext& context) const = 0;

  // Live state added to the step's JSON whenever it is sent; `attempts` are the step's stored
  // attempts when it is the current step, else empty.
  virtual void Present(const Protocol&, std::span<const store::QuizAttemptRow> /*attempts*/,
                       nlohmann::json& /*step*/) const {}

  // Checks `body` ({"response": ..., "meta": ...}) and says what it stores. Errors:
  // kInvalidArgument naming the field; kConflict when the answer does not fit the step's state
  // (the engine adds the current step); kUnavailable / kInternal for the server's failures.
  virtual base::StatusOr<StepWrite> Accept(const AnswerContext& context,
                                           const nlohmann::json& body) const = 0;

  // Reply fields for an identical retry of the request that answered the step (quiz:
  // {"correct": true}).
  virtual nlohmann::json ReplayReply() const { return nlohmann::json::object(); }
};

// The step type of `kind`; every StepKind has one (steps/step_types.cc).
const StepType& StepTypeFor(StepKind kind);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STEPS_STEP_TYPE_H_
