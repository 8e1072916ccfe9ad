#include "study/responses.h"

#include <gtest/gtest.h>

namespace scalestudy::study {
namespace {

using nlohmann::json;

std::vector<FormField> Fields() {
  FormField choice{"drink", "Which drink?", FormFieldType::kChoice, true, {"Juice", "Water"}};
  FormField likert{"easy", "Easy?", FormFieldType::kLikert, true, {"1", "2", "3", "4", "5"}};
  FormField text{"comments", "Comments", FormFieldType::kText, false, {}, 10};
  FormField number{"age", "Age", FormFieldType::kNumber, false, {}, 1000, 18, 99};
  return {choice, likert, text, number};
}

std::string FieldOf(const base::StatusOr<json>& result) {
  return result.ok() ? "" : result.status().field();
}

TEST(FormResponseTest, AcceptsValidAnswersAndKeepsOnlyTheFields) {
  auto ok = ParseFormResponse(
      {{"response", {{"drink", "Water"}, {"easy", 5}, {"comments", "a, \"b\"\nc"}, {"age", 30}}}},
      Fields());
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ((*ok)["comments"], "a, \"b\"\nc");
  // Optional fields may be missing, null or empty.
  auto minimal = ParseFormResponse(
      {{"response", {{"drink", "Juice"}, {"easy", 1}, {"comments", ""}, {"age", nullptr}}}},
      Fields());
  ASSERT_TRUE(minimal.ok());
  EXPECT_FALSE((*minimal).contains("comments"));
}

TEST(FormResponseTest, NamesTheOffendingField) {
  const std::vector<std::pair<json, std::string>> cases = {
      {{{"response", {{"easy", 3}}}}, "response.drink"},                       // required missing
      {{{"response", {{"drink", "Milk"}, {"easy", 3}}}}, "response.drink"},    // not an option
      {{{"response", {{"drink", 0}, {"easy", 3}}}}, "response.drink"},         // index, not string
      {{{"response", {{"drink", "Water"}, {"easy", 6}}}}, "response.easy"},    // out of 1..5
      {{{"response", {{"drink", "Water"}, {"easy", 2.5}}}}, "response.easy"},  // not an integer
      {{{"response", {{"drink", "Water"}, {"easy", 2}, {"comments", "01234567890"}}}},
       "response.comments"},  // longer than 10
      {{{"response", {{"drink", "Water"}, {"easy", 2}, {"age", 17}}}}, "response.age"},
      {{{"response", {{"drink", "Water"}, {"easy", 2}, {"comments", std::string("a\0b", 3)}}}},
       "response.comments"},  // a NUL would be raw in surveys.csv
      {{{"response", {{"drink", "Water"}, {"easy", 2}, {"age", "30"}}}}, "response.age"},
      {{{"response", {{"drink", "Water"}, {"easy", 2}, {"extra", 1}}}}, "response.extra"},
      {{{"response", json::array()}}, "response"},
      {{{"answer", json::object()}}, "answer"},
      {json::array(), ""},
  };
  for (const auto& [body, field] : cases) {
    auto result = ParseFormResponse(body, Fields());
    ASSERT_TRUE(!result.ok()) << body;
    EXPECT_EQ(FieldOf(result), field) << body;
    EXPECT_FALSE(result.status().message().empty());
  }
}

// max_length counts characters (Unicode code points), as a browser's maxlength does, not bytes.
TEST(FormResponseTest, TextLengthCountsCharactersNotBytes) {
  std::string ten, eleven;
  for (int i = 0; i < 10; ++i) ten += "\xc3\xa9";  // 10 x U+00E9, 20 bytes
  eleven = ten + "\xe2\x82\xac";                   // + U+20AC, 3 bytes
  auto ok = ParseFormResponse({{"response", {{"drink", "Water"}, {"easy", 2}, {"comments", ten}}}},
                              Fields());
  EXPECT_TRUE(ok.ok()) << FieldOf(ok);
  auto long_text = ParseFormResponse(
      {{"response", {{"drink", "Water"}, {"easy", 2}, {"comments", eleven}}}}, Fields());
  ASSERT_EQ(FieldOf(long_text), "response.comments");
  EXPECT_NE(long_text.status().message().find("10 characters"), std::string::npos)
      << long_text.status().message();
}

// The instructions are acknowledged with an empty object; anything inside is refused, as for
// every other kind.
TEST(AcknowledgementTest, OnlyAnEmptyResponse) {
  EXPECT_TRUE(CheckAcknowledgement({{"response", json::object()}}).ok());
  const base::Status unknown = CheckAcknowledgement({{"response", {{"foo", 1}}}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.code(), base::StatusCode::kInvalidArgument);
  EXPECT_EQ(unknown.field(), "response.foo");
  EXPECT_EQ(CheckAcknowledgement({{"response", json::object()}, {"meta", {}}}).field(), "meta");
}

TEST(QueryResponseTest, MapsValuesToLevelsWithTheSignConvention) {
  FeedbackType scale;  // epsilon 0.1
  auto a = ParseQueryResponse({{"response", {{"value", 1.0}}}}, scale);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ((*a).level, 20);  // +1 = strongly prefer A = the top level
  auto b = ParseQueryResponse({{"response", {{"value", -0.3}}}}, scale);
  EXPECT_EQ((*b).level, 7);
  EXPECT_DOUBLE_EQ((*b).value, -0.3);
  FeedbackType soft{FeedbackKind::kSoftChoice, 1.0};
  for (auto [value, level] : {std::pair{-1, 0}, {0, 1}, {1, 2}}) {
    auto r = ParseQueryResponse({{"response", {{"value", value}}}}, soft);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*r).level, level);
  }
  auto meta = ParseQueryResponse(
      {{"response", {{"value", 0.0}}},
       {"meta", {{"rt_ms", 812.6}, {"replays", 2}, {"moved", false}, {"blur", 1}}}},
      scale);
  ASSERT_TRUE(meta.ok());
  EXPECT_EQ(*(*meta).rt_ms, 813);
  EXPECT_EQ(*(*meta).replays, 2);
  EXPECT_FALSE(*(*meta).moved);
  EXPECT_EQ((*meta).meta["blur"], 1);  // kept as sent
  auto negative_replays =
      ParseQueryResponse({{"response", {{"value", 0.0}}}, {"meta", {{"replays", -1}}}}, scale);
  EXPECT_EQ(negative_replays.status().field(), "meta.replays");
}

// Every number a client sends has a finite range, checked before it is converted: huge values
// are refused naming the field instead of wrapping around when stored.
TEST(QueryResponseTest, MeasurementsOutsideTheirRangesAreRefused) {
  FeedbackType scale;
  auto field = [&](const json& meta) {
    auto r = ParseQueryResponse({{"response", {{"value", 0.0}}}, {"meta", meta}}, scale);
    return r.ok() ? "" : r.status().field();
  };
  const json huge = {1e300, 9223372036854775807LL, 18446744073709551615ULL, -1};
  for (const auto& v : huge) {
    EXPECT_EQ(field({{"rt_ms", v}}), "meta.rt_ms") << v;
    for (const char* counter : {"replays", "syncs", "plays_a", "plays_b", "blurs", "focuses"})
      EXPECT_EQ(field({{counter, v}}), std::string("meta.") + counter) << v;
  }
  EXPECT_EQ(field({{"rt_ms", kMaxResponseTimeMs}}), "");
  EXPECT_EQ(field({{"rt_ms", kMaxResponseTimeMs + 1}}), "meta.rt_ms");
  EXPECT_EQ(field({{"replays", kMaxCounter}}), "");
  EXPECT_EQ(field({{"replays", kMaxCounter + 1}}), "meta.replays");
  EXPECT_EQ(field({{"replays", 1.5}}), "meta.replays");
  EXPECT_EQ(field({{"ended_a", 1}}), "meta.ended_a");
  EXPECT_EQ(field({{"tap_to_play", "yes"}}), "meta.tap_to_play");
  EXPECT_EQ(field({{"slider_start", 1e300}}), "meta.slider_start");
  auto stored = ParseQueryResponse(
      {{"response", {{"value", 0.0}}}, {"meta", {{"rt_ms", 86399999.6}, {"replays", 1000000}}}},
      scale);
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(*(*stored).rt_ms, 86400000);
  EXPECT_EQ(*(*stored).replays, 1000000);
}

TEST(QuizResponseTest, AttemptNumbersHaveARange) {
  const std::vector<QuizQuestion> quiz = {{"q", "?", {"a", "b"}, 1, ""}};
  auto field = [&](const json& attempt) {
    auto r =
        ParseQuizResponse({{"response", {{"attempt", attempt}, {"answers", {{"q", 1}}}}}}, quiz);
    return r.ok() ? "" : r.status().field();
  };
  EXPECT_EQ(field(1), "");
  EXPECT_EQ(field(kMaxCounter), "");
  for (const json& v : {json(0), json(kMaxCounter + 1), json(1e14), json(9223372036854775807LL),
                        json(18446744073709551615ULL)})
    EXPECT_EQ(field(v), "response.attempt") << v;
}

}  // namespace
}  // namespace scalestudy::study
