#include "study/responses.h"

#include <gtest/gtest.h>

namespace scalestudy::study {
namespace {

using nlohmann::json;

std::vector<FormField> Fields() {
  FormField choice{"drink", "Which drink?", FormField::Type::kChoice, true, {"Juice", "Water"}};
  FormField likert{"easy", "Easy?", FormField::Type::kLikert, true, {"1", "2", "3", "4", "5"}};
  FormField text{"comments", "Comments", FormField::Type::kText, false, {}, 10};
  FormField number{"age", "Age", FormField::Type::kNumber, false, {}, 1000, 18, 99};
  return {choice, likert, text, number};
}

std::string FieldOf(const std::variant<json, FieldError>& result) {
  return std::holds_alternative<FieldError>(result) ? std::get<FieldError>(result).field : "";
}

TEST(FormResponseTest, AcceptsValidAnswersAndKeepsOnlyTheFields) {
  auto ok = ParseFormResponse(
      {{"response", {{"drink", "Water"}, {"easy", 5}, {"comments", "a, \"b\"\nc"}, {"age", 30}}}},
      Fields());
  ASSERT_TRUE(std::holds_alternative<json>(ok));
  EXPECT_EQ(std::get<json>(ok)["comments"], "a, \"b\"\nc");
  // Optional fields may be missing, null or empty.
  auto minimal = ParseFormResponse(
      {{"response", {{"drink", "Juice"}, {"easy", 1}, {"comments", ""}, {"age", nullptr}}}},
      Fields());
  ASSERT_TRUE(std::holds_alternative<json>(minimal));
  EXPECT_FALSE(std::get<json>(minimal).contains("comments"));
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
      {{{"response", {{"drink", "Water"}, {"easy", 2}, {"age", "30"}}}}, "response.age"},
      {{{"response", {{"drink", "Water"}, {"easy", 2}, {"extra", 1}}}}, "response.extra"},
      {{{"response", json::array()}}, "response"},
      {{{"answer", json::object()}}, "answer"},
      {json::array(), ""},
  };
  for (const auto& [body, field] : cases) {
    auto result = ParseFormResponse(body, Fields());
    ASSERT_TRUE(std::holds_alternative<FieldError>(result)) << body;
    EXPECT_EQ(FieldOf(result), field) << body;
    EXPECT_FALSE(std::get<FieldError>(result).message.empty());
  }
}

// max_length counts characters (Unicode code points), as a browser's maxlength does, not bytes.
TEST(FormResponseTest, TextLengthCountsCharactersNotBytes) {
  std::string ten, eleven;
  for (int i = 0; i < 10; ++i) ten += "\xc3\xa9";  // 10 x U+00E9, 20 bytes
  eleven = ten + "\xe2\x82\xac";                   // + U+20AC, 3 bytes
  auto ok = ParseFormResponse({{"response", {{"drink", "Water"}, {"easy", 2}, {"comments", ten}}}},
                              Fields());
  EXPECT_TRUE(std::holds_alternative<json>(ok)) << FieldOf(ok);
  auto long_text = ParseFormResponse(
      {{"response", {{"drink", "Water"}, {"easy", 2}, {"comments", eleven}}}}, Fields());
  ASSERT_EQ(FieldOf(long_text), "response.comments");
  EXPECT_NE(std::get<FieldError>(long_text).message.find("10 characters"), std::string::npos)
      << std::get<FieldError>(long_text).message;
}

// The instructions are acknowledged with an empty object; anything inside is refused, as for
// every other kind.
TEST(AcknowledgementTest, OnlyAnEmptyResponse) {
  EXPECT_FALSE(CheckAcknowledgement({{"response", json::object()}}));
  auto unknown = CheckAcknowledgement({{"response", {{"foo", 1}}}});
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->field, "response.foo");
  EXPECT_EQ(CheckAcknowledgement({{"response", json::object()}, {"meta", {}}})->field, "meta");
}

TEST(QueryResponseTest, MapsValuesToLevelsWithTheSignConvention) {
  FeedbackType scale;  // epsilon 0.1
  auto a = ParseQueryResponse({{"response", {{"value", 1.0}}}}, scale);
  ASSERT_TRUE(std::holds_alternative<QueryResponse>(a));
  EXPECT_EQ(std::get<QueryResponse>(a).level, 20);  // +1 = strongly prefer A = the top level
  auto b = ParseQueryResponse({{"response", {{"value", -0.3}}}}, scale);
  EXPECT_EQ(std::get<QueryResponse>(b).level, 7);
  EXPECT_DOUBLE_EQ(std::get<QueryResponse>(b).value, -0.3);
  FeedbackType soft{FeedbackType::Kind::kSoftChoice, 1.0};
  for (auto [value, level] : {std::pair{-1, 0}, {0, 1}, {1, 2}}) {
    auto r = ParseQueryResponse({{"response", {{"value", value}}}}, soft);
    ASSERT_TRUE(std::holds_alternative<QueryResponse>(r));
    EXPECT_EQ(std::get<QueryResponse>(r).level, level);
  }
  auto meta = ParseQueryResponse(
      {{"response", {{"value", 0.0}}},
       {"meta", {{"rt_ms", 812.6}, {"replays", 2}, {"moved", false}, {"blur", 1}}}},
      scale);
  ASSERT_TRUE(std::holds_alternative<QueryResponse>(meta));
  EXPECT_EQ(*std::get<QueryResponse>(meta).rt_ms, 813);
  EXPECT_EQ(*std::get<QueryResponse>(meta).replays, 2);
  EXPECT_FALSE(*std::get<QueryResponse>(meta).moved);
  EXPECT_EQ(std::get<QueryResponse>(meta).meta["blur"], 1);  // kept as sent
  auto negative_replays =
      ParseQueryResponse({{"response", {{"value", 0.0}}}, {"meta", {{"replays", -1}}}}, scale);
  EXPECT_EQ(std::get<FieldError>(negative_replays).field, "meta.replays");
}

// Every number a client sends has a finite range, checked before it is converted: huge values
// are refused naming the field instead of wrapping around when stored.
TEST(QueryResponseTest, MeasurementsOutsideTheirRangesAreRefused) {
  FeedbackType scale;
  auto field = [&](const json& meta) {
    auto r = ParseQueryResponse({{"response", {{"value", 0.0}}}, {"meta", meta}}, scale);
    return std::holds_alternative<FieldError>(r) ? std::get<FieldError>(r).field : "";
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
  ASSERT_TRUE(std::holds_alternative<QueryResponse>(stored));
  EXPECT_EQ(*std::get<QueryResponse>(stored).rt_ms, 86400000);
  EXPECT_EQ(*std::get<QueryResponse>(stored).replays, 1000000);
}

TEST(QuizResponseTest, AttemptNumbersHaveARange) {
  const std::vector<QuizQuestion> quiz = {{"q", "?", {"a", "b"}, 1}};
  auto field = [&](const json& attempt) {
    auto r =
        ParseQuizResponse({{"response", {{"attempt", attempt}, {"answers", {{"q", 1}}}}}}, quiz);
    return std::holds_alternative<FieldError>(r) ? std::get<FieldError>(r).field : "";
  };
  EXPECT_EQ(field(1), "");
  EXPECT_EQ(field(kMaxCounter), "");
  for (const json& v : {json(0), json(kMaxCounter + 1), json(1e14), json(9223372036854775807LL),
                        json(18446744073709551615ULL)})
    EXPECT_EQ(field(v), "response.attempt") << v;
}

}  // namespace
}  // namespace scalestudy::study
