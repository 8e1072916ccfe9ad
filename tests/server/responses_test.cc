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

}  // namespace
}  // namespace scalestudy::study
