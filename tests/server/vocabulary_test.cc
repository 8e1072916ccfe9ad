// The vocabulary: every word parses back to its enum, unknown words name the known ones, and the
// algorithms' words are the learner's.
#include "vocabulary/vocabulary.h"

#include <gtest/gtest.h>

#include "learner/query_selection.h"
#include "study/study_learner.h"
#include "vocabulary/step_kind.h"

namespace scalestudy::study {
namespace {

template <typename Enum, typename Parse>
void ExpectRoundTrip(std::initializer_list<Enum> values, Parse parse) {
  for (Enum value : values) {
    auto parsed = parse(ToString(value));
    ASSERT_TRUE(parsed.ok()) << ToString(value);
    EXPECT_EQ(*parsed, value);
  }
  const auto unknown = parse("no such word");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.status().code(), base::StatusCode::kInvalidArgument);
  EXPECT_NE(unknown.status().message().find(ToString(*values.begin())), std::string::npos)
      << unknown.status().message();  // names the known words
}

TEST(VocabularyTest, EveryWordParsesBackToItsValue) {
  ExpectRoundTrip(
      {ParticipantStatus::kStarted, ParticipantStatus::kInProgress, ParticipantStatus::kCompleted,
       ParticipantStatus::kWithdrawn, ParticipantStatus::kReturned},
      ParseParticipantStatus);
  ExpectRoundTrip({BlockRole::kLearning, BlockRole::kValidation}, ParseBlockRole);
  ExpectRoundTrip({FeedbackKind::kScale, FeedbackKind::kSoftChoice}, ParseFeedbackKind);
  ExpectRoundTrip({Algorithm::kInformationGain, Algorithm::kMaxRegret, Algorithm::kRandom},
                  ParseAlgorithm);
  ExpectRoundTrip(
      {AttentionExpectation::kA, AttentionExpectation::kEqual, AttentionExpectation::kB},
      ParseAttentionExpectation);
  ExpectRoundTrip({DeletionReason::kWithdrawn, DeletionReason::kAdmin}, ParseDeletionReason);
  ExpectRoundTrip({FormFieldType::kChoice, FormFieldType::kText, FormFieldType::kNumber,
                   FormFieldType::kLikert},
                  ParseFormFieldType);
  ExpectRoundTrip(
      {ClientEventKind::kVisibility, ClientEventKind::kBlur, ClientEventKind::kFocus,
       ClientEventKind::kReload, ClientEventKind::kReplay, ClientEventKind::kSync,
       ClientEventKind::kVideoError, ClientEventKind::kStall, ClientEventKind::kTapToPlay},
      ParseClientEventKind);
}

// The spellings the database's CHECK constraints and the API use (migrations/, docs/api.md).
TEST(VocabularyTest, WordsAreTheStoredOnes) {
  EXPECT_EQ(ToString(FeedbackKind::kSoftChoice), "soft_choice");
  EXPECT_EQ(ToString(ParticipantStatus::kInProgress), "in_progress");
  EXPECT_EQ(ToString(Algorithm::kInformationGain), "information");
}

// A step kind is an open word (each step type declares its own): any plain word parses, as
// itself; anything else is refused by what it is.
TEST(VocabularyTest, AStepKindIsAnyPlainWord) {
  for (const char* word : {"consent", "attention_check", "practice2", "video"})
    EXPECT_EQ(ToString(ParseStepKind(word).value()), word);
  for (const char* word : {"", "Query", "2nd", "_x", "a-b", "a b", "x'); DROP TABLE steps;--"}) {
    const auto kind = ParseStepKind(word);
    ASSERT_FALSE(kind.ok()) << word;
    EXPECT_EQ(kind.status().code(), base::StatusCode::kInvalidArgument);
    EXPECT_NE(kind.status().message().find("not a plain word"), std::string::npos);
  }
}

TEST(VocabularyTest, AlgorithmsAreTheLearnersStrategiesByTheSameWord) {
  for (Algorithm a : {Algorithm::kInformationGain, Algorithm::kMaxRegret, Algorithm::kRandom})
    EXPECT_EQ(learner::ToString(ToQueryStrategy(a)), ToString(a));
}

TEST(VocabularyTest, OnlyStartedAndInProgressAreActive) {
  EXPECT_TRUE(IsActive(ParticipantStatus::kStarted));
  EXPECT_TRUE(IsActive(ParticipantStatus::kInProgress));
  EXPECT_FALSE(IsActive(ParticipantStatus::kCompleted));
  EXPECT_FALSE(IsActive(ParticipantStatus::kReturned));
  EXPECT_FALSE(IsActive(ParticipantStatus::kWithdrawn));
}

}  // namespace
}  // namespace scalestudy::study
