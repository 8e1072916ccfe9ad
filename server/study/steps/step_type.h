// A kind of step as one object that owns all of its parts: its word (kind(), vocabulary/
// step_kind.h), its protocol section or block fragment (ParseSection, ParseBlockFragment,
// TrajectoryIds), where its steps go in a participant's plan (place, Plan), what the page is given
// when it is shown (Payload), what an answer to it does and stores (Accept), and its exported table
// (table). The protocol parser, the planner, the engine and the export iterate over the
// registration table (StepTypes(), steps/step_types.cc); none of them names a kind. The engine
// keeps only the generic flow (docs/architecture.md, "Step types"): it finds the step, handles
// retries and conflicts, waits for a learning slot when a step asks for its posterior, and writes
// the step's rows in one transaction with the next step.
//
// Step types are stateless singletons; everything they need comes in the context, the posterior
// included: they never see the engine's session cache. Called under the participant's lock, from
// request threads (Plan and the fragment hooks: while a protocol is read).
#ifndef SERVER_STUDY_STEPS_STEP_TYPE_H_
#define SERVER_STUDY_STEPS_STEP_TYPE_H_

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "base/status.h"
#include "store/step_table.h"
#include "store/stores.h"
#include "study/session.h"
#include "study/step_plan.h"
#include "study/study_context.h"
#include "vocabulary/step_kind.h"

namespace scalestudy::study::protocol_parsing {
class Node;
}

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
  // The end shown because an answer ended the study early (StepFlow::kEnd: declined consent).
  bool ended_early = false;
};

// A kind's own rows of step `step_id`, written in a transaction the engine opens.
using StepRowsWrite = std::function<base::Status(store::Stores&, std::int64_t step_id)>;

// What a step shows: its payload (the step's JSON beside id, kind, index, total) and what the
// kind stores of it when it is first served (a query: the pair shown); null: nothing.
struct StepPayload {
  nlohmann::json payload = nlohmann::json::object();
  StepRowsWrite served;
};

// This answer's update of its block's posterior (kinds whose Learns() is true): the engine keeps
// it for the rest of the request (the next step's query is selected from it) and makes it the
// block's posterior once the answer is committed.
using PosteriorUpdate = std::function<void(BlockPosterior)>;

// An answer's place: the step row being answered and its earlier tries.
struct AnswerContext : StepContext {
  const store::StepRow& step;
  std::span<const StepTry> tries;     // of this step, oldest first
  const std::string& request_sha256;  // of the whole request body
  const PosteriorUpdate& learned;
};

// Where an accepted answer takes the participant.
enum class StepFlow {
  kAdvance,  // to the next step of their plan
  kStay,     // to this step again, the answer kept as a try (AnswerContext::tries)
  kEnd,      // to the end, early: their status becomes "returned" (declined consent)
};

// What an accepted answer does, computed before the transaction: where it leads, and the kind's
// own typed write.
struct StepWrite {
  StepFlow flow = StepFlow::kAdvance;
  // The step's own rows, written in the answer's transaction. Null: nothing of its own.
  StepRowsWrite write;
  // Stored by an earlier identical request: reply as then, write nothing.
  bool already_stored = false;
  // Fields the reply carries beside "next" (quiz: {"correct": bool}).
  nlohmann::json reply = nlohmann::json::object();
};

// Where a kind's steps go in a participant's plan (PlanSteps, step_plan.h): the study's opening
// (before the first block), each block (before its questions, among them, after them), the
// study's closing. Within a place, steps follow the registration order; among a block's
// questions, by the queries shown before them (PlannedStep::query_index), then registration order.
enum class PlanPlace { kOpening, kBeforeBlock, kInBlock, kAfterBlock, kClosing };

struct PlanContext {
  const Protocol& protocol;
  BlockPosition block_position{};  // the block places only
  BlockIndex block_index{};
};

// A kind's top-level section of a protocol file.
struct ProtocolSection {
  const char* key;  // "consent"
  // When every protocol must have it: the hint of the "missing" error ("{\"code\"}"); else null.
  const char* required = nullptr;
};

class StepType {
 public:
  virtual ~StepType() = default;

  virtual StepKind kind() const = 0;

  // The kind's top-level section of a protocol file ("consent", "quiz"); null: none.
  // ParseSection reads it (called only when the file has it) into the protocol's fields, with
  // errors that name its JSON path; ApplyDefaults sets what the section may leave out, in the
  // protocol's language, before any section is read. The sections are read in registration
  // order, after "model" and before "blocks" (a condition's survey_labels name the post-survey's
  // fields).
  virtual std::optional<ProtocolSection> section() const { return std::nullopt; }
  virtual base::Status ParseSection(const protocol_parsing::Node& /*section*/,
                                    Protocol& /*protocol*/) const {
    return base::Status::Ok();
  }
  virtual void ApplyDefaults(Protocol& /*protocol*/) const {}

  // The key of the kind's fragment in a protocol block ("attention_checks", "practice"); null:
  // none. ParseBlockFragment reads it (called only when the block has the key) with errors that
  // name its JSON path (protocol_node.h). TrajectoryIds: the trajectory ids it names, each with
  // its JSON path below the block ("attention_checks[0].a"), checked against the set when a study
  // opens (FindUnknownTrajectory).
  virtual const char* block_key() const { return nullptr; }
  virtual base::Status ParseBlockFragment(const protocol_parsing::Node& /*fragment*/,
                                          Block& /*block*/) const {
    return base::Status::Ok();
  }
  virtual std::vector<std::pair<std::string, std::string>> TrajectoryIds(
      const Block& /*block*/) const {
    return {};
  }

  // Where the kind's steps go in the plan; Plan appends them there (called at that place only,
  // for each block at a block's places).
  virtual PlanPlace place() const = 0;
  virtual void Plan(const PlanContext& /*context*/, std::vector<PlannedStep>& /*steps*/) const {}

  // The columns of the participants table the kind writes, exported with the participants.
  virtual std::vector<store::ParticipantColumn> participant_columns() const { return {}; }

  // The table the kind stores its answers in (and the one it joins), exported and copied with the
  // study (its migration creates them); null: none of its own (its rows are in the store's).
  virtual const store::StepTable* table() const { return nullptr; }

  // The kind the page and the API are told; attention checks are shown as queries.
  virtual StepKind shown_as() const { return kind(); }
  // Whether the step needs its block's posterior, when shown or answered at `planned` (then the
  // request waits for a learning slot first: fifo_gate.h).
  virtual bool Learns(const Protocol&, const PlannedStep&) const { return false; }

  // The payload of the step at `context.planned`. An error is the server's (kInternal or
  // kUnavailable), never the participant's.
  virtual base::StatusOr<StepPayload> Payload(const StepContext& context) const = 0;

  // Live state added to the step's JSON whenever it is sent; `tries` are the step's when it is
  // the current step, else empty.
  virtual void Present(const Protocol&, std::span<const StepTry> /*tries*/,
                       nlohmann::json& /*step*/) const {}

  // The tries of step `step_id` as its kind stored them (its write on StepFlow::kStay), oldest
  // first, when a participant's session is read: a kind whose answers may stay gives back each
  // try's request hash and response as the engine kept them (StepTry).
  virtual base::StatusOr<std::vector<StepTry>> LoadTries(store::Database& /*db*/,
                                                         std::int64_t /*step_id*/) const {
    return std::vector<StepTry>{};
  }

  // Checks `body` ({"response": ..., "meta": ...}) and says what it stores. Errors:
  // kInvalidArgument naming the field; kConflict when the answer does not fit the step's state
  // (the engine adds the current step); kUnavailable / kInternal for the server's failures.
  virtual base::StatusOr<StepWrite> Accept(const AnswerContext& context,
                                           const nlohmann::json& body) const = 0;

  // Reply fields for an identical retry of the request that answered the step, whose body was
  // `stored` (quiz: {"correct": true}; practice: its feedback again).
  virtual nlohmann::json ReplayReply(const StepContext& /*context*/,
                                     const nlohmann::json& /*stored*/) const {
    return nlohmann::json::object();
  }

  // The pair (set indices) of the question at `next`, when it is known before the step shown
  // before it is answered, so the page can load its videos early (NextQuestionPrefetch).
  virtual std::optional<std::pair<int, int>> KnownPair(const StepContext& /*shown*/,
                                                       const PlannedStep& /*next*/) const {
    return std::nullopt;
  }
};

// The registration table: every kind's step type, in registration order (steps/step_types.cc).
std::span<const StepType* const> StepTypes();
// The step type of `kind`, or null when no registered type declares that word (a stored step
// of a kind this build does not know).
const StepType* FindStepType(const StepKind& kind);
// The step type of a registered `kind`: a planned step's, or a stored step's (each is checked
// when its session is read, study/session.cc).
const StepType& StepTypeFor(const StepKind& kind);
// The first trajectory id a block's fragment names (StepType::TrajectoryIds) that `set` does not
// hold: its JSON path in the protocol ("blocks[1].practice.b") and the id.
struct UnknownTrajectory {
  std::string field, id;
};
std::optional<UnknownTrajectory> FindUnknownTrajectory(const Protocol& protocol,
                                                       const learner::TrajectorySet& set);
// The kinds' own tables (StepType::table, each after the table it joins), in registration order:
// what the export and the copy of a study carry beside the store's tables.
std::vector<const store::StepTable*> StepTables();
// What the store's export, copy and results are told of the kinds: their words, their tables
// (StepTables) and the words of the kinds whose steps are a block's questions
// (PlanPlace::kInBlock).
store::StepKinds StoredStepKinds();

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STEPS_STEP_TYPE_H_
