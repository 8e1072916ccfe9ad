// The study's rows in SQLite: every SQL statement the study engine needs, on one connection. The
// engine wraps each request's calls in one Transaction; nothing here commits on its own.
#ifndef SERVER_STORE_STUDY_STORE_H_
#define SERVER_STORE_STUDY_STORE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "store/database.h"
#include "study/vocabulary.h"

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
  std::optional<std::string> condition;              // the between-subject condition's id
};

struct StepRow {
  std::int64_t id = 0;
  int index = 0;
  std::string public_id;
  study::StepKind kind = study::StepKind::kConsent;
  std::optional<int> block_position;
  std::string payload_json;
  // When the step was first served, UTC ISO 8601 with milliseconds; empty at insert: now.
  std::string shown_at;
  std::optional<std::string> request_sha256;  // set once answered
  std::optional<std::string> response_json;
};

struct QueryRow {
  int block_position = 0;
  int query_index = 0;
  study::BlockRole role = study::BlockRole::kLearning;
  study::FeedbackKind feedback = study::FeedbackKind::kScale;
  double epsilon = 0.1;
  study::Algorithm algorithm = study::Algorithm::kInformationGain;
  std::string trajectory_a, trajectory_b;
  double score = 0.0;
};

struct AnswerRow {
  int level = 0;
  double value = 0.0;
  std::optional<std::int64_t> rt_ms;
  std::optional<double> slider_start;
  std::optional<bool> moved;
  std::optional<std::int64_t> replays;
  std::string meta_json;
  std::optional<std::string> posterior_mean_w_json;
  std::optional<double> posterior_mean_alpha, acceptance_rate;
  double query_score = 0.0;
  std::optional<double> posterior_mean_sigma;  // learned sigma only (migration 0009)
};

// The posterior of a learning block after `answer_count` answers (posterior_snapshots).
struct PosteriorSnapshotRow {
  int block_position = 0;
  int answer_count = 0;
  std::string mean_w_json, sd_w_json;  // JSON arrays of d numbers
  double mean_alpha = 0.0, sd_alpha = 0.0;
  double step_size = 0.0;
  std::optional<std::string> samples_json;     // the block's last answer only (migration 0003)
  std::optional<double> mean_sigma, sd_sigma;  // learned sigma only (migration 0009)
};

// A learning block's answered query, for replaying its posterior.
struct AnsweredQuery {
  int block_position = 0;
  int query_index = 0;
  std::string trajectory_a, trajectory_b;
  int level = 0;
};

struct QuizAttemptRow {
  int attempt = 0;
  std::string request_sha256;
  std::string response_json;
  bool correct = false;
};

// An answered attention check (attention_checks).
struct AttentionCheckRow {
  int block_position = 0;
  int check_index = 0;
  std::string trajectory_a, trajectory_b;
  study::AttentionExpectation expect = study::AttentionExpectation::kEqual;
  int level = 0;
  double value = 0.0;
  bool passed = false;
  std::optional<std::int64_t> rt_ms;
  std::string meta_json = "{}";
};

// A client event (client_events), as the page sent it (study/client_events.h).
struct ClientEventRow {
  std::string step_public_id;  // of the participant's step it happened on; "" or another's: null
  study::ClientEventKind kind = study::ClientEventKind::kVisibility;
  std::string detail_json = "{}";
  double client_time_ms = 0;
  std::string tab;
  std::int64_t seq = 0;
};

struct StudyCounts {
  std::int64_t participants = 0, completed = 0, answers = 0;
};

class StudyStore {
 public:
  explicit StudyStore(Database& db) : db_(db) {}
  Database& db() { return db_; }

  // Inserts the study, or checks that the stored protocol is the same. A changed protocol is
  // accepted only while the study has no participants (their step plans depend on it).
  Status EnsureStudy(const std::string& id, const std::string& title,
                     const std::string& protocol_json, const std::string& protocol_sha256,
                     bool open);
  // The SHA-256 of the protocol the study was served with; nullopt for an unknown study.
  StatusOr<std::optional<std::string>> StoredProtocolSha256(const std::string& study_id);
  StatusOr<bool> IsOpen(const std::string& study_id);
  Status SetOpen(const std::string& study_id, bool open);
  StatusOr<StudyCounts> Counts(const std::string& study_id);
  // Participants who count against the cap (everyone not withdrawn).
  StatusOr<std::int64_t> ActiveParticipants(const std::string& study_id);
  // The slot for the next participant: one more than the highest given so far (atomic inside
  // the caller's BEGIN IMMEDIATE transaction).
  StatusOr<std::int64_t> NextCounterbalanceSlot(const std::string& study_id);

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
  // Progress: current step index, status, last seen now.
  Status UpdateProgress(std::int64_t participant_id, int current_step,
                        study::ParticipantStatus status);
  Status RecordConsent(std::int64_t participant_id, const std::string& version, bool given);

  Status InsertBlockOrder(std::int64_t participant_id, const std::vector<int>& order);
  StatusOr<std::vector<int>> LoadBlockOrder(std::int64_t participant_id);

  // Inserts the step (its id field is ignored) and returns its row id.
  StatusOr<std::int64_t> InsertStep(std::int64_t participant_id, const StepRow& step);
  StatusOr<std::vector<StepRow>> LoadSteps(std::int64_t participant_id);
  Status MarkStepAnswered(std::int64_t step_id, const std::string& request_sha256,
                          const std::string& response_json);

  Status InsertQuery(std::int64_t step_id, const QueryRow& query);
  StatusOr<QueryRow> LoadQuery(std::int64_t step_id);
  Status InsertAnswer(std::int64_t step_id, const AnswerRow& answer);
  // The answered learning queries of a participant, by block position then query index.
  StatusOr<std::vector<AnsweredQuery>> LoadLearningAnswers(std::int64_t participant_id);

  Status InsertRating(std::int64_t step_id, int block_position, const std::string& trajectory,
                      int rating);
  Status InsertSurvey(std::int64_t step_id, study::StepKind kind, const std::string& response_json);
  Status InsertAttentionCheck(std::int64_t step_id, const AttentionCheckRow& check);
  Status InsertQuizAttempt(std::int64_t step_id, const QuizAttemptRow& attempt);
  // Stores the event unless the participant's (tab, seq) is stored already; whether it was new.
  StatusOr<bool> InsertClientEvent(std::int64_t participant_id, const ClientEventRow& event);
  StatusOr<std::int64_t> CountClientEvents(std::int64_t participant_id);
  StatusOr<std::vector<QuizAttemptRow>> LoadQuizAttempts(std::int64_t step_id);
  // Deletes the participant and, by the schema's cascades, every row of theirs; records that a
  // deletion happened (study and reason only). False when there was no such participant.
  StatusOr<bool> DeleteParticipant(const std::string& study_id, std::int64_t participant_id,
                                   study::DeletionReason reason);

  // The stored admin token's SHA-256 (hex), if one was generated.
  StatusOr<std::optional<std::string>> AdminTokenHash();
  Status InsertAdminToken(const std::string& sha256);
  // Admin login sessions by the SHA-256 of their id; times as UTC ISO 8601 text (utc_time.h).
  Status InsertAdminSession(const std::string& sha256, const std::string& created_at,
                            const std::string& expires_at);
  // Whether the session exists, is not revoked and expires after `now`.
  StatusOr<bool> AdminSessionValid(const std::string& sha256, const std::string& now);
  Status RevokeAdminSession(const std::string& sha256, const std::string& now);
  Status DeleteExpiredAdminSessions(const std::string& now);

  Status InsertPosteriorSnapshot(std::int64_t participant_id, const PosteriorSnapshotRow& row);
  // A participant's snapshots, by block position and answer count.
  StatusOr<std::vector<PosteriorSnapshotRow>> LoadPosteriorSnapshots(std::int64_t participant_id);

 private:
  Database& db_;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_STUDY_STORE_H_
