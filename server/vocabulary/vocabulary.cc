#include "vocabulary/vocabulary.h"

#include <span>
#include <string>
#include <utility>

namespace scalestudy::study {
namespace {

template <typename Enum>
using Words = std::span<const std::pair<Enum, std::string_view>>;

template <typename Enum>
std::string_view WordOf(Enum value, Words<Enum> words) {
  for (const auto& [v, word] : words)
    if (v == value) return word;
  std::abort();  // every enumerator has a word: a missing one is a bug
}

template <typename Enum>
base::StatusOr<Enum> ParseWord(std::string_view word, Words<Enum> words, std::string_view what) {
  std::string known;
  for (const auto& [v, w] : words) {
    if (w == word) return v;
    known += (known.empty() ? "" : ", ") + std::string(w);
  }
  return base::Status::InvalidArgument(
      "", "unknown " + std::string(what) + " '" + std::string(word) + "' (known: " + known + ")");
}

constexpr std::pair<ParticipantStatus, std::string_view> kStatuses[] = {
    {ParticipantStatus::kStarted, "started"},     {ParticipantStatus::kInProgress, "in_progress"},
    {ParticipantStatus::kCompleted, "completed"}, {ParticipantStatus::kWithdrawn, "withdrawn"},
    {ParticipantStatus::kReturned, "returned"},   {ParticipantStatus::kTimedOut, "timed_out"}};

constexpr std::pair<BlockRole, std::string_view> kRoles[] = {
    {BlockRole::kLearning, "learning"}, {BlockRole::kValidation, "validation"}};

constexpr std::pair<FeedbackKind, std::string_view> kFeedbackKinds[] = {
    {FeedbackKind::kScale, "scale"}, {FeedbackKind::kSoftChoice, "soft_choice"}};

constexpr std::pair<Algorithm, std::string_view> kAlgorithms[] = {
    {Algorithm::kInformationGain, "information"},
    {Algorithm::kMaxRegret, "regret"},
    {Algorithm::kRandom, "random"}};

constexpr std::pair<AttentionExpectation, std::string_view> kExpectations[] = {
    {AttentionExpectation::kA, "a"},
    {AttentionExpectation::kEqual, "equal"},
    {AttentionExpectation::kB, "b"}};

constexpr std::pair<DeletionReason, std::string_view> kDeletionReasons[] = {
    {DeletionReason::kWithdrawn, "withdrawn"}, {DeletionReason::kAdmin, "admin"}};

constexpr std::pair<FormFieldType, std::string_view> kFieldTypes[] = {
    {FormFieldType::kChoice, "choice"},
    {FormFieldType::kText, "text"},
    {FormFieldType::kNumber, "number"},
    {FormFieldType::kLikert, "likert"}};

constexpr std::pair<ClientEventKind, std::string_view> kClientEventKinds[] = {
    {ClientEventKind::kVisibility, "visibility"},
    {ClientEventKind::kBlur, "blur"},
    {ClientEventKind::kFocus, "focus"},
    {ClientEventKind::kReload, "reload"},
    {ClientEventKind::kReplay, "replay"},
    {ClientEventKind::kSync, "sync"},
    {ClientEventKind::kVideoError, "video_error"},
    {ClientEventKind::kStall, "stall"},
    {ClientEventKind::kTapToPlay, "tap_to_play"}};

}  // namespace

std::string_view ToString(ParticipantStatus status) {
  return WordOf<ParticipantStatus>(status, kStatuses);
}
base::StatusOr<ParticipantStatus> ParseParticipantStatus(std::string_view word) {
  return ParseWord<ParticipantStatus>(word, kStatuses, "participant status");
}
bool IsActive(ParticipantStatus status) {
  return status == ParticipantStatus::kStarted || status == ParticipantStatus::kInProgress;
}

std::string_view ToString(BlockRole role) { return WordOf<BlockRole>(role, kRoles); }
base::StatusOr<BlockRole> ParseBlockRole(std::string_view word) {
  return ParseWord<BlockRole>(word, kRoles, "block role");
}

std::string_view ToString(FeedbackKind kind) { return WordOf<FeedbackKind>(kind, kFeedbackKinds); }
base::StatusOr<FeedbackKind> ParseFeedbackKind(std::string_view word) {
  return ParseWord<FeedbackKind>(word, kFeedbackKinds, "feedback type");
}

std::string_view ToString(Algorithm algorithm) { return WordOf<Algorithm>(algorithm, kAlgorithms); }
base::StatusOr<Algorithm> ParseAlgorithm(std::string_view word) {
  return ParseWord<Algorithm>(word, kAlgorithms, "query strategy");
}

std::string_view ToString(AttentionExpectation expectation) {
  return WordOf<AttentionExpectation>(expectation, kExpectations);
}
base::StatusOr<AttentionExpectation> ParseAttentionExpectation(std::string_view word) {
  return ParseWord<AttentionExpectation>(word, kExpectations, "expectation");
}

std::string_view ToString(DeletionReason reason) {
  return WordOf<DeletionReason>(reason, kDeletionReasons);
}
base::StatusOr<DeletionReason> ParseDeletionReason(std::string_view word) {
  return ParseWord<DeletionReason>(word, kDeletionReasons, "deletion reason");
}

std::string_view ToString(FormFieldType type) { return WordOf<FormFieldType>(type, kFieldTypes); }
base::StatusOr<FormFieldType> ParseFormFieldType(std::string_view word) {
  return ParseWord<FormFieldType>(word, kFieldTypes, "field type");
}

std::string_view ToString(ClientEventKind kind) {
  return WordOf<ClientEventKind>(kind, kClientEventKinds);
}
base::StatusOr<ClientEventKind> ParseClientEventKind(std::string_view word) {
  return ParseWord<ClientEventKind>(word, kClientEventKinds, "client event kind");
}

namespace {
template <typename Enum>
std::vector<std::string> ListOf(Words<Enum> words) {
  std::vector<std::string> out;
  for (const auto& [_, word] : words) out.emplace_back(word);
  return out;
}
}  // namespace

template <>
std::vector<std::string> WordsOf<ParticipantStatus>() {
  return ListOf<ParticipantStatus>(kStatuses);
}
template <>
std::vector<std::string> WordsOf<BlockRole>() {
  return ListOf<BlockRole>(kRoles);
}
template <>
std::vector<std::string> WordsOf<FeedbackKind>() {
  return ListOf<FeedbackKind>(kFeedbackKinds);
}
template <>
std::vector<std::string> WordsOf<Algorithm>() {
  return ListOf<Algorithm>(kAlgorithms);
}
template <>
std::vector<std::string> WordsOf<AttentionExpectation>() {
  return ListOf<AttentionExpectation>(kExpectations);
}
template <>
std::vector<std::string> WordsOf<DeletionReason>() {
  return ListOf<DeletionReason>(kDeletionReasons);
}
template <>
std::vector<std::string> WordsOf<FormFieldType>() {
  return ListOf<FormFieldType>(kFieldTypes);
}
template <>
std::vector<std::string> WordsOf<ClientEventKind>() {
  return ListOf<ClientEventKind>(kClientEventKinds);
}

}  // namespace scalestudy::study
