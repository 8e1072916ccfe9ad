// Participants and their steps: registration rows, the block order, the steps shown and
// answered, progress, consent, the page's client events, deletion. On one connection; the
// engine wraps each request's calls in one Transaction, nothing here commits on its own.
#ifndef SERVER_STORE_PARTICIPANT_STORE_H_
#define SERVER_STORE_PARTICIPANT_STORE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "store/database.h"
#include "vocabulary/step_kind.h"
#include "vocabulary/vocabulary.h"

namespace scalestudy::store {

struct ParticipantRow {
  std::int64_t id = 0;
  std::string study_id;
  std::string token_nonce;
  std::uint64_t seed = 0;
  std::int64_t counterbalance_slot = 0;
  study::ParticipantStatus status = study::ParticipantStatus::kStarted;
  int current_step = 0;
  std::optional<std::string> prolific_pid, prolific_study_id, prolific_session_id, label;
  std::optional<std::string> condition;  // the between-subject condition's id (migration 0010)
  // How many times the participant's progress was written (migration 0011): what a server holding
  // the participant in memory compares to find that another server moved them on.
  std::int64_t revision = 0;
  int protocol_version = 1;  // the version they registered under, served to the end (0014)
  std::string created_at;    // registration (stored time text): participants.max_minutes from it
  bool preview = false;
};

struct NewParticipant {
  std::string study_id;
  std::string token_sha256;
  std::string token_nonce;
  std::uint64_t seed = 0;
  std::int64_t counterbalance_slot = 0;
  std::optional<std::string> label, prolific_pid, prolific_study_id, prolific_session_id,
      mturk_worker_id, mturk_assignment_id, user_agent;
  std::optional<std::string> client_request_sha256;  // of the registration's client_request_id
  // Registration, by the engine's clock (the one participants.max_minutes is judged by); none:
  // the database's.
  std::optional<std::string> created_at;
  std::optional<std::string> condition;  // the between-subject condition's id
  bool preview = false;                  // a preview link's participant (migration 0013)
  int protocol_version = 1;              // the study's current version (study/protocol_versions.h)
};

struct StepRow {
  std::int64_t id = 0;
  int index = 0;
  std::string public_id;
  study::StepKind kind;
  std::optional<int> block_position;
  std::string payload_json;
  // When the step was first served, UTC ISO 8601 with milliseconds; empty at insert: now.
  std::string shown_at;
  std::optional<std::string> request_sha256;  // set once answered
  std::optional<std::string> response_json;
};

// A client event (client_events), as the page sent it (study/client_events.h).
struct ClientEventRow {
  std::string step_public_id;  // of the participant's step it happened on; "" or another's: null
  study::ClientEventKind kind = study::ClientEventKind::kVisibility;
  std::string detail_json = "{}";
  std::int64_t client_time_ms = 0;  // whole milliseconds since 1970
  std::string tab;
  std::int64_t seq = 0;
};

class ParticipantStore {
 public:
  explicit ParticipantStore(Database& db) : db_(db) {}

  // Participants who count against the cap: everyone but those who withdrew, returned (declined
  // consent) or timed out, previews left out.
  StatusOr<std::int64_t> ActiveParticipants(const std::string& study_id);
  // How many preview participants the study has now (a preview's slot: previews see every
  // block order in turn without taking the study's slots).
  StatusOr<std::int64_t> PreviewParticipants(const std::string& study_id);
  // Deletes every preview participant of the study (their rows cascade); how many.
  StatusOr<std::int64_t> DeletePreviews(const std::string& study_id);
  // Takes the next registration's counterbalancing slot from the study's counter (migration
  // 0011): distinct and gap-free across every server on the database, because the counter's row
  // stays locked until the caller's transaction ends (and a rollback gives the slot back). Call
  // it first in a registration's transaction: it also orders concurrent registrations of the
  // study, so that what they check next (the cap, a returning Prolific id) sees the others.
  // A slot freed by a participant who will not complete (free_slots, migration 0015) is taken
  // first, the smallest, and the counter left as it was.
  StatusOr<std::int64_t> TakeCounterbalanceSlot(const std::string& study_id);
  // Times out every active participant of the study (previews too) registered before
  // `registered_before` (a stored time: the caller's clock minus participants.max_minutes):
  // status timed_out, and their slots (not the previews') freed. How many.
  StatusOr<std::int64_t> TimeOutOverdue(const std::string& study_id,
                                        const std::string& registered_before);
  // Times out one participant at `revision` (kConflict "revision" when another server moved
  // them on) and frees their slot unless they are a preview.
  Status TimeOut(const ParticipantRow& participant);
  // Gives `participant`'s slot back for the next registration (not a preview's); `reason` is
  // timed_out, returned or withdrawn. Idempotent.
  Status FreeSlot(const ParticipantRow& participant, study::ParticipantStatus reason);

  // (token nonce, token hash) of some participant of the study, to check the server secret.
  StatusOr<std::optional<std::pair<std::string, std::string>>> AnyParticipantToken(
      const std::string& study_id);
  StatusOr<std::int64_t> InsertParticipant(const NewParticipant& participant);
  StatusOr<std::optional<ParticipantRow>> FindParticipantByTokenHash(const std::string& sha256);
  StatusOr<std::optional<ParticipantRow>> FindParticipantByProlificId(const std::string& study_id,
                                                                      const std::string& pid);
  // The participant registered with the client_request_id whose SHA-256 is `sha256`.
  StatusOr<std::optional<ParticipantRow>> FindParticipantByClientRequest(
      const std::string& study_id, const std::string& sha256);
  // The participant's revision now; nullopt when the participant no longer exists.
  StatusOr<std::optional<std::int64_t>> Revision(std::int64_t participant_id);
  // Progress: current step index, status, last seen now; the revision goes from `revision` to
  // `revision` + 1. kConflict (field "revision") when the stored revision is not `revision`:
  // another server wrote the participant since it was read, and nothing is written.
  Status UpdateProgress(std::int64_t participant_id, std::int64_t revision, int current_step,
                        study::ParticipantStatus status);
  Status RecordConsent(std::int64_t participant_id, const std::string& version, bool given);

  Status InsertBlockOrder(std::int64_t participant_id, const std::vector<int>& order);
  StatusOr<std::vector<int>> LoadBlockOrder(std::int64_t participant_id);

  // Inserts the step (its id field is ignored) and returns its row id.
  StatusOr<std::int64_t> InsertStep(std::int64_t participant_id, const StepRow& step);
  StatusOr<std::vector<StepRow>> LoadSteps(std::int64_t participant_id);
  Status MarkStepAnswered(std::int64_t step_id, const std::string& request_sha256,
                          const std::string& response_json);

  // Stores the event unless the participant's (tab, seq) is stored already; whether it was new.
  StatusOr<bool> InsertClientEvent(std::int64_t participant_id, const ClientEventRow& event);
  StatusOr<std::int64_t> CountClientEvents(std::int64_t participant_id);

  // Deletes the participant and, by the schema's cascades, every row of theirs; records that a
  // deletion happened (study and reason only). False when there was no such participant.
  StatusOr<bool> DeleteParticipant(const std::string& study_id, std::int64_t participant_id,
                                   study::DeletionReason reason);

 private:
  Database& db_;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_PARTICIPANT_STORE_H_
