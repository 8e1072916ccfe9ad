#include "learner/trajectory_set.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace scalestudy::learner {
namespace {

TEST(TrajectorySetCsvTest, ParsesWithAnIdColumn) {
  auto set = ParseTrajectorySetCsv("id,speed,lane\na,1.5,0\nb,-2,1e-3\n\"c\",0,1\n", "t.csv");
  ASSERT_TRUE(set.ok()) << set.status().message();
  EXPECT_EQ(set->size(), 3);
  EXPECT_EQ(set->dimension(), 2);
  EXPECT_EQ(set->feature_names(), (std::vector<std::string>{"speed", "lane"}));
  EXPECT_EQ(set->ids(), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_DOUBLE_EQ(set->features()(1, 1), 1e-3);
  EXPECT_EQ(set->IndexOf("c"), 2);
  EXPECT_EQ(set->IndexOf("z"), -1);
}

TEST(TrajectorySetCsvTest, WithoutIdColumnIdsAreRowNumbers) {
  auto set = ParseTrajectorySetCsv("f0,f1\r\n1,2\r\n3,4\r\n\r\n5,6\r\n", "t.csv");
  ASSERT_TRUE(set.ok()) << set.status().message();
  EXPECT_EQ(set->ids(), (std::vector<std::string>{"0", "1", "2"}));
  EXPECT_DOUBLE_EQ(set->features()(2, 0), 5.0);
}

TEST(TrajectorySetTest, RewardsGapAndOptimum) {
  auto set = ParseTrajectorySetCsv("a,b\n1,0\n0,1\n2,2\n", "t.csv");
  ASSERT_TRUE(set.ok());
  Vector w(2);
  w << 1, -1;
  EXPECT_DOUBLE_EQ(set->MaxRewardGap(w), 2.0);  // rewards 1, -1, 0
  EXPECT_EQ(set->Optimal(w), 0);
}

struct BadCsv {
  const char* name;
  const char* text;
  const char* expected;  // substring of the error, including line (and column)
};

void PrintTo(const BadCsv& bad, std::ostream* out) { *out << bad.name; }

class TrajectorySetBadCsvTest : public ::testing::TestWithParam<BadCsv> {};

TEST_P(TrajectorySetBadCsvTest, RejectedWithFileLineAndColumn) {
  const BadCsv& bad = GetParam();
  auto set = ParseTrajectorySetCsv(bad.text, "bad.csv");
  ASSERT_FALSE(set.ok()) << bad.name;
  EXPECT_NE(set.status().message().find(bad.expected), std::string::npos)
      << bad.name << ": " << set.status().message();
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, TrajectorySetBadCsvTest,
    ::testing::Values(
        BadCsv{"NonNumeric", "a,b\n1,2\n3,x\n", "bad.csv:3:2: 'x' is not a number"},
        BadCsv{"TrailingGarbage", "a,b\n1,2\n3,4kg\n", "bad.csv:3:2:"},
        BadCsv{"EmptyCell", "a,b\n1,\n3,4\n", "bad.csv:2:2:"},
        BadCsv{"Ragged", "a,b\n1,2\n3,4,5\n", "bad.csv:3: expected 2 columns"},
        BadCsv{"RaggedShort", "id,a,b\nx,1,2\ny,3\n", "bad.csv:3: expected 3 columns"},
        BadCsv{"NaN", "a,b\n1,nan\n3,4\n", "bad.csv:2:2: 'nan' is not a finite number"},
        BadCsv{"Inf", "a,b\n1,2\n-inf,4\n", "bad.csv:3:1: '-inf' is not a finite number"},
        BadCsv{"OneTrajectory", "a,b\n1,2\n", "bad.csv:2: found 1 trajectories"},
        BadCsv{"HeaderOnly", "a,b\n", "found 0 trajectories"},
        BadCsv{"Empty", "", "bad.csv:1: empty file"}, BadCsv{"BlankOnly", "\n  \n", "empty file"},
        BadCsv{"DuplicateId", "id,a\nx,1\ny,2\nx,3\n", "bad.csv:4:1: duplicate trajectory id 'x'"},
        BadCsv{"EmptyId", "id,a\nx,1\n,2\n", "bad.csv:3:1: empty trajectory id"},
        BadCsv{"NoFeatures", "id\nx\ny\n", "bad.csv:1: the header names no feature columns"},
        BadCsv{"EmptyFeatureName", "a,,c\n1,2,3\n4,5,6\n", "bad.csv:1:2: empty feature name"},
        BadCsv{"UnterminatedQuote", "a,b\n\"1,2\n3,4\n", "bad.csv:2: unterminated"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(TrajectorySetCsvTest, MissingFileNamesThePath) {
  auto set = LoadTrajectorySetCsv("/nonexistent/features.csv");
  ASSERT_FALSE(set.ok());
  EXPECT_NE(set.status().message().find("/nonexistent/features.csv"), std::string::npos);
}

// The authors' exported feature sets load as they are (optional: skipped without ../shared).
TEST(TrajectorySetCsvTest, ReferenceFeatureSetsLoad) {
  const std::filesystem::path dir = SCALESTUDY_REFERENCE_DIR;
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no reference data at " << dir;
  const std::pair<const char*, std::pair<int, int>> files[] = {
      {"driverextended_features.csv", {207, 10}},
      {"driver_features.csv", {312, 4}},
      {"fetch_features.csv", {120, 8}}};
  for (const auto& [name, shape] : files) {
    auto set = LoadTrajectorySetCsv((dir / name).string());
    ASSERT_TRUE(set.ok()) << set.status().message();
    EXPECT_EQ(set->size(), shape.first) << name;
    EXPECT_EQ(set->dimension(), shape.second) << name;
  }
}

}  // namespace
}  // namespace scalestudy::learner
