// The study's vocabulary: every word that names a kind of thing and is stored, sent or exported
// has one enum here and one spelling, the same in the protocol files, on the wire (docs/api.md),
// in the database (the CHECK constraints in migrations/) and in the exports. The kinds of step are
// no enum: each step type declares its own word (step_kind.h).
// Each enum has one ToString / Parse pair; Parse names the known words when it fails
// (kInvalidArgument, no field: the caller knows which field it read).
//
// The store sees this header (its rows carry these enums and convert at the SQL boundary); it
// depends on base/ only.
#ifndef SERVER_VOCABULARY_VOCABULARY_H_
#define SERVER_VOCABULARY_VOCABULARY_H_

#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"

namespace scalestudy::study {

// Where a participant is (participants.status): registered, answering, done, deleted on their
// request (the row survives only in deletion counts), or declined consent.
enum class ParticipantStatus {
  kStarted,
  kInProgress,
  kCompleted,
  kWithdrawn,
  kReturned,
  kTimedOut  // past the protocol's participants.max_minutes: nothing more is stored
};
std::string_view ToString(ParticipantStatus status);
base::StatusOr<ParticipantStatus> ParseParticipantStatus(std::string_view word);
// Whether the participant may still answer (started or in progress).
bool IsActive(ParticipantStatus status);

// What a block's answers are for (queries.role): learning a posterior, or scoring it.
enum class BlockRole { kLearning, kValidation };
std::string_view ToString(BlockRole role);
base::StatusOr<BlockRole> ParseBlockRole(std::string_view word);

// How a query is answered (queries.feedback): a slider on an epsilon grid, or A / equal / B.
enum class FeedbackKind { kScale, kSoftChoice };
std::string_view ToString(FeedbackKind kind);
base::StatusOr<FeedbackKind> ParseFeedbackKind(std::string_view word);

// How a query was chosen (queries.algorithm): information gain (eq. 13), max regret (eq. 14),
// or a random pair (validation blocks). The words are learner::ToString(QueryStrategy)'s.
enum class Algorithm { kInformationGain, kMaxRegret, kRandom };
std::string_view ToString(Algorithm algorithm);
base::StatusOr<Algorithm> ParseAlgorithm(std::string_view word);

// The answer an attention check expects (attention_checks.expect): A preferred, about equal, or
// B preferred.
enum class AttentionExpectation { kA, kEqual, kB };
std::string_view ToString(AttentionExpectation expectation);
base::StatusOr<AttentionExpectation> ParseAttentionExpectation(std::string_view word);

// Why a participant's rows were deleted (deletions.reason): they withdrew, or an experimenter
// deleted them.
enum class DeletionReason { kWithdrawn, kAdmin };
std::string_view ToString(DeletionReason reason);
base::StatusOr<DeletionReason> ParseDeletionReason(std::string_view word);

// A field of the preference form or the post-survey.
enum class FormFieldType { kChoice, kText, kNumber, kLikert };
std::string_view ToString(FormFieldType type);
base::StatusOr<FormFieldType> ParseFormFieldType(std::string_view word);

// What the participant's page reports besides the answers (client_events.kind): the tab hidden or
// shown, the window losing or regaining focus, a reload, a video replayed, the videos synced, a
// video that failed to load or stalled, the browser refusing to autoplay.
enum class ClientEventKind {
  kVisibility,
  kBlur,
  kFocus,
  kReload,
  kReplay,
  kSync,
  kVideoError,
  kStall,
  kTapToPlay
};
std::string_view ToString(ClientEventKind kind);
base::StatusOr<ClientEventKind> ParseClientEventKind(std::string_view word);

// Every word of one of the enums above, in their order: the allowed values of a data
// dictionary (the export's codebook). Defined for each enum of this header.
template <typename Enum>
std::vector<std::string> WordsOf();

}  // namespace scalestudy::study

#endif  // SERVER_VOCABULARY_VOCABULARY_H_
