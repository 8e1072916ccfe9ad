// The analysis (`scalestudy analyze`): the statistics against closed forms, and the measures of a
// bot-made database against a validation log-likelihood computed here, independently of the
// learner, from the posterior samples the server stored and the validation answers in the
// database.
#include <gtest/gtest.h>

#include <boost/math/special_functions/erf.hpp>
#include <cmath>
#include <fstream>
#include <numbers>
#include <numeric>
#include <sstream>

#include "analysis/analysis_report.h"
#include "analysis/bar_chart_svg.h"
#include "analysis/mixed_validation.h"
#include "analysis/statistics.h"
#include "analysis/study_analysis.h"
#include "analysis/study_measures.h"
#include "bot/study_bot.h"
#include "cli/commands.h"
#include "study/steps/step_type.h"
#include "study/study_learner.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

TEST(StatisticsTest, MeanAndStandardErrorByHand) {
  const std::vector<double> values = {2, 4, 9};  // mean 5, squares 9 + 1 + 16 = 26
  const auto s = analysis::Summarize(values);
  EXPECT_EQ(s.n, 3);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.standard_error, std::sqrt(26.0 / 2.0) / std::sqrt(3.0), 1e-12);
  EXPECT_TRUE(std::isnan(analysis::Summarize(std::vector<double>{1.0}).standard_error));
  EXPECT_TRUE(std::isnan(analysis::Summarize(std::vector<double>{}).mean));
}

TEST(StatisticsTest, PairedTTestMatchesTheClosedFormsOfOneAndTwoDegreesOfFreedom) {
  // n = 2: d = {2, 3}, mean 2.5, s = sqrt(0.5), se = 0.5, t = 5. With 1 degree of freedom the t
  // distribution is Cauchy: F(t) = 1/2 + atan(t) / pi, so p = 1 - 2 atan(|t|) / pi.
  const std::vector<double> a2 = {3, 5}, b2 = {1, 2};
  const auto t2 = analysis::PairedTTest(a2, b2).value();
  EXPECT_EQ(t2.degrees_of_freedom, 1);
  EXPECT_NEAR(t2.t, 5.0, 1e-12);
  EXPECT_NEAR(t2.p_value, 1.0 - 2.0 * std::atan(5.0) / std::numbers::pi, 1e-12);
  // n = 3: d = {1, 2, 6}, mean 3, s^2 = (4 + 1 + 9) / 2 = 7, t = 3 / sqrt(7 / 3). With 2 degrees
  // of freedom F(t) = 1/2 + t / (2 sqrt(2 + t^2)), so p = 1 - |t| / sqrt(2 + t^2).
  const std::vector<double> a3 = {1, 2, 6}, b3 = {0, 0, 0};
  const auto t3 = analysis::PairedTTest(a3, b3).value();
  const double t = 3.0 / std::sqrt(7.0 / 3.0);
  EXPECT_NEAR(t3.t, t, 1e-12);
  EXPECT_NEAR(t3.p_value, 1.0 - t / std::sqrt(2.0 + t * t), 1e-12);
  // Swapping a and b flips t, keeps p.
  const auto swapped = analysis::PairedTTest(b3, a3).value();
  EXPECT_NEAR(swapped.t, -t, 1e-12);
  EXPECT_NEAR(swapped.p_value, t3.p_value, 1e-15);
}

TEST(StatisticsTest, PairedTTestEdgeCases) {
  const std::vector<double> one = {1}, two = {1, 2}, three = {1, 2, 3};
  EXPECT_FALSE(analysis::PairedTTest(one, one).has_value());    // fewer than 2 pairs
  EXPECT_FALSE(analysis::PairedTTest(two, three).has_value());  // unpaired
  const std::vector<double> shifted = {2, 3, 4};
  const auto constant = analysis::PairedTTest(shifted, three).value();  // d = 1, 1, 1
  EXPECT_TRUE(std::isinf(constant.t));
  EXPECT_EQ(constant.p_value, 0.0);
  EXPECT_EQ(analysis::PairedTTest(three, three).value().p_value, 1.0);
}

// Welch's t-test against an independent computation: the moments by hand, and p by integrating
// Student's t density (with lgamma, at the fractional df) numerically, not with Boost.
TEST(StatisticsTest, WelchTTestMatchesItsDefinitionAndNumericalIntegration) {
  const std::vector<double> a = {10.1, 12.3, 9.8, 11.5, 13.0}, b = {8.2, 9.1, 7.7, 10.4};
  auto mean = [](const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  auto variance = [&](const std::vector<double>& v) {
    double sum = 0.0;
    for (double x : v) sum += (x - mean(v)) * (x - mean(v));
    return sum / static_cast<double>(v.size() - 1);
  };
  const double qa = variance(a) / 5.0, qb = variance(b) / 4.0;
  const double t = (mean(a) - mean(b)) / std::sqrt(qa + qb);
  const double df = std::pow(qa + qb, 2) / (qa * qa / 4.0 + qb * qb / 3.0);
  // p = 2 * integral_{|t|}^{inf} of the t density, with x = |t| + u / (1 - u), Simpson's rule.
  auto density = [df](double x) {
    return std::exp(std::lgamma((df + 1) / 2) - std::lgamma(df / 2) -
                    0.5 * std::log(df * std::numbers::pi) - (df + 1) / 2 * std::log1p(x * x / df));
  };
  const int steps = 20000;
  double integral = 0.0;
  for (int i = 0; i <= steps; ++i) {
    const double u = std::min(static_cast<double>(i) / steps, 1.0 - 1e-12);
    const double weight = (i == 0 || i == steps) ? 1 : (i % 2 ? 4 : 2);
    integral += weight * density(std::fabs(t) + u / (1 - u)) / ((1 - u) * (1 - u));
  }
  const double p = 2.0 * integral / (3.0 * steps);
  const auto welch = analysis::WelchTTest(a, b).value();
  EXPECT_EQ(welch.n_a, 5);
  EXPECT_EQ(welch.n_b, 4);
  EXPECT_NEAR(welch.mean_difference, mean(a) - mean(b), 1e-12);
  EXPECT_NEAR(welch.t, t, 1e-12);
  EXPECT_NEAR(welch.degrees_of_freedom, df, 1e-12);
  EXPECT_GT(df, 3.0);  // fractional, between min(n) - 1 and n_a + n_b - 2
  EXPECT_LT(df, 7.0);
  EXPECT_NEAR(welch.p_value, p, 1e-6);
  // Equal sizes and variances: Student's pooled t with 2n - 2 degrees of freedom.
  const std::vector<double> c = {1, 2, 3, 4}, d = {3, 4, 5, 6};
  const auto equal = analysis::WelchTTest(c, d).value();
  EXPECT_NEAR(equal.degrees_of_freedom, 6.0, 1e-12);
  EXPECT_NEAR(equal.t, -2.0 / std::sqrt(5.0 / 3.0 * 0.5), 1e-12);
  // Edge cases.
  EXPECT_FALSE(analysis::WelchTTest(std::vector<double>{1}, c).has_value());
  const auto same = analysis::WelchTTest(std::vector<double>{2, 2}, std::vector<double>{2, 2, 2});
  EXPECT_EQ(same->p_value, 1.0);
  const auto apart = analysis::WelchTTest(std::vector<double>{1, 1}, std::vector<double>{2, 2});
  EXPECT_TRUE(std::isinf(apart->t));
  EXPECT_EQ(apart->p_value, 0.0);
}

// Hedges' g: two small cases by hand, and a large sample drawn with a known effect of 0.5.
TEST(StatisticsTest, HedgesGByHandAndOnALargeSample) {
  // a = {1, 2, 3}: mean 2, variance 1; b = {2, 3, 4, 5}: mean 3.5, variance 5/3; pooled s^2 =
  // (2 * 1 + 3 * 5/3) / 5 = 7/5; J = 1 - 3 / (4 * 7 - 9) = 16/19.
  const std::vector<double> a = {1, 2, 3}, b = {2, 3, 4, 5};
  const auto g = analysis::HedgesGIndependent(a, b);
  const double expected = 16.0 / 19.0 * -1.5 / std::sqrt(7.0 / 5.0);
  EXPECT_NEAR(g.g, expected, 1e-12);
  const double se = std::sqrt(7.0 / 12.0 + expected * expected / 14.0);
  EXPECT_NEAR(g.low, expected - 1.959963984540054 * se, 1e-12);
  EXPECT_NEAR(g.high, expected + 1.959963984540054 * se, 1e-12);
  // Paired (g_z): d = {1, 2, 6}, mean 3, s = sqrt(7), J = 1 - 3 / (4 * 2 - 1) = 4/7.
  const std::vector<double> x = {1, 2, 6}, zero = {0, 0, 0};
  EXPECT_NEAR(analysis::HedgesGPaired(x, zero).g, 4.0 / 7.0 * 3.0 / std::sqrt(7.0), 1e-12);
  // 2000 + 2000 values at the normal quantiles of (i + 1/2) / n, the second shifted by -0.5:
  // g estimates 0.5 and its interval covers it; the interval narrows as 1 / sqrt(n).
  std::vector<double> p(2000), q(2000);
  for (int i = 0; i < 2000; ++i) {
    const double z = std::sqrt(2.0) * boost::math::erf_inv(2.0 * (i + 0.5) / 2000 - 1.0);
    p[static_cast<size_t>(i)] = z;
    q[static_cast<size_t>(i)] = z - 0.5;
  }
  const auto large = analysis::HedgesGIndependent(p, q);
  EXPECT_NEAR(large.g, 0.5, 0.01);
  EXPECT_LT(large.low, 0.5);
  EXPECT_GT(large.high, 0.5);
  EXPECT_NEAR(large.high - large.low, 2 * 1.96 * std::sqrt(2.0 / 2000 + 0.25 / 8000), 1e-3);
  EXPECT_TRUE(std::isnan(analysis::HedgesGIndependent(zero, zero).g));
}

TEST(BarChartSvgTest, OneBarAndOneWhiskerPerCondition) {
  analysis::BarChart chart{"Log <likelihood>",
                           "LL",
                           {{"A & B", -3.0, 0.5}, {"C", -1.0, 0.2}},
                           std::nullopt,
                           std::nullopt};
  const std::string svg = analysis::BarChartSvg(chart);
  auto count = [&](const std::string& what) { return CountOccurrences(svg, what); };
  EXPECT_EQ(count("class=\"bar\""), 2u);
  EXPECT_EQ(count("class=\"error-bar\""), 2u);
  EXPECT_NE(svg.find("A &amp; B"), std::string::npos);
  EXPECT_NE(svg.find("Log &lt;likelihood&gt;"), std::string::npos);
  EXPECT_EQ(svg.find("A & B"), std::string::npos);
}

// P(level | psi) of the paper's eq. 9/12 written out here: the N(psi, sigma^2) mass of the level's
// rounding bin [mu - epsilon/2, mu + epsilon/2], the end bins open.
double LevelProbability(int level, double psi, double epsilon, double sigma) {
  const int levels = static_cast<int>(std::lround(2.0 / epsilon)) + 1;
  const double mu = -1.0 + level * epsilon;
  auto cdf = [&](double x) { return 0.5 * std::erfc(-(x - psi) / (sigma * std::sqrt(2.0))); };
  const double upper = level == levels - 1 ? 1.0 : cdf(mu + epsilon / 2);
  const double lower = level == 0 ? 0.0 : cdf(mu - epsilon / 2);
  return upper - lower;
}

class AnalysisTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(TempDir("analysis"));
    db_ = new std::string(*dir_ + "/study.sqlite3");
    // The shipped first Fetch experiment (three learning blocks, a validation block, a Likert
    // post-survey) with its features file in the temporary folder, so the command can read it.
    // The light sampler: these tests check the analysis against independent computations from
    // the same stored data, whatever its posterior's quality.
    json text = ProtocolServedFrom("fetch_experiment1", *dir_);
    UseLightSampler(text);
    protocol_path_ = new std::string(*dir_ + "/protocol.json");
    std::ofstream(*protocol_path_) << text.dump(2);
    protocol_ = new study::Protocol(study::LoadProtocol(*protocol_path_).value());

    TestServer server(*protocol_, *db_, *dir_);
    bot::BotOptions options{server.url(), protocol_->study_id, 5, 2, 11};
    options.sigma = 0.2;
    ASSERT_EQ(bot::RunBots(options, SetFor(*protocol_)).completed, 5);
    // Two who stop part of the way: 30 steps in (some blocks done), and just after consent.
    for (int steps : {30, 1}) {
      options.participants = 1;
      options.max_steps = steps;
      options.seed += 1;
      bot::RunBots(options, SetFor(*protocol_));
    }
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete db_;
    delete protocol_path_;
    delete protocol_;
  }

  std::vector<analysis::ParticipantMeasures> Measure(analysis::PosteriorSource source,
                                                     bool include_incomplete) {
    auto learner = study::StudyLearner::Create(*protocol_, SetFor(*protocol_)).value();
    auto db = store::Database::Open(*db_).value();
    return analysis::MeasureStudy(*db, *protocol_, *learner, source, include_incomplete).value();
  }

  static std::string* dir_;
  static std::string* db_;
  static std::string* protocol_path_;
  static study::Protocol* protocol_;
};
std::string* AnalysisTest::dir_ = nullptr;
std::string* AnalysisTest::db_ = nullptr;
std::string* AnalysisTest::protocol_path_ = nullptr;
study::Protocol* AnalysisTest::protocol_ = nullptr;

TEST_F(AnalysisTest, LogLikelihoodMatchesAnIndependentComputationFromTheStoredSamples) {
  const auto measures = Measure(analysis::PosteriorSource::kStoredOrReplay, false);
  ASSERT_EQ(measures.size(), 5u);
  const learner::TrajectorySet& set = SetFor(*protocol_);
  const double sigma = protocol_->model.sigma;
  auto db = store::Database::Open(*db_).value();
  int checked = 0;
  for (const auto& m : measures) {
    // The validation answers (trajectory rows, level, epsilon), straight from the tables.
    struct Validation {
      int a, b, level;
      double epsilon;
    };
    std::vector<Validation> validation;
    auto v = db->Query(
                   "SELECT q.trajectory_a, q.trajectory_b, a.level, q.epsilon FROM answers a "
                   "JOIN queries q ON q.step_id = a.step_id JOIN steps s ON s.id = a.step_id "
                   "WHERE s.participant_id = ? AND q.role = 'validation'",
                   m.participant_id)
                 .value();
    while (v.Step().value())
      validation.push_back({set.IndexOf(v.ColumnText(0)), set.IndexOf(v.ColumnText(1)),
                            static_cast<int>(v.ColumnInt(2)), v.ColumnDouble(3)});
    ASSERT_EQ(validation.size(), 10u);
    // The stored final posterior of each learning block.
    auto s = db->Query(
                   "SELECT b.block_index, ps.samples_json FROM posterior_snapshots ps "
                   "JOIN block_assignments b ON b.participant_id = ps.participant_id "
                   "AND b.position = ps.block_position WHERE ps.participant_id = ? "
                   "AND ps.samples_json IS NOT NULL",
                   m.participant_id)
                 .value();
    int blocks = 0;
    while (s.Step().value()) {
      ++blocks;
      const int block_index = static_cast<int>(s.ColumnInt(0));
      const json samples = json::parse(s.ColumnText(1));
      ASSERT_EQ(samples["w"].size(), static_cast<size_t>(protocol_->model.sampler.num_samples));
      // log (1/M sum_m prod_v P(level_v | psi_v(w_m, alpha_m))), psi of eq. 7 with delta(w) the
      // largest reward difference over the set, found here by brute force.
      double mean = 0.0;
      for (size_t k = 0; k < samples["w"].size(); ++k) {
        learner::Vector w(set.dimension());
        for (int j = 0; j < set.dimension(); ++j) w[j] = samples["w"][k][j].get<double>();
        const double alpha = samples["alpha"][k].get<double>();
        double best = -INFINITY, worst = INFINITY;
        for (int i = 0; i < set.size(); ++i) {
          best = std::max(best, set.feature(i).dot(w));
          worst = std::min(worst, set.feature(i).dot(w));
        }
        const double delta = best - worst;
        ASSERT_NEAR(samples["delta"][k].get<double>(), delta, 1e-6 * delta);
        double product = 1.0;
        for (const auto& q : validation) {
          const double gap = (set.feature(q.a) - set.feature(q.b)).dot(w);
          const double psi = std::clamp(gap / (alpha * delta), -1.0, 1.0);
          product *= LevelProbability(q.level, psi, q.epsilon, sigma);
        }
        mean += product / static_cast<double>(samples["w"].size());
      }
      ASSERT_TRUE(m.validation_log_likelihood.count(block_index));
      EXPECT_NEAR(m.validation_log_likelihood.at(block_index), std::log(mean), 1e-6);
      ++checked;
    }
    EXPECT_EQ(blocks, 3);
    EXPECT_EQ(m.validation_log_likelihood.size(), 3u);
  }
  EXPECT_EQ(checked, 15);
}

// The appendix's "Validation Set with Mixture Data": the first 3 validation answers and the last 3
// of the soft-choice random block, under each learning block's posterior after its first 7
// answers (the one the study had then: its stored snapshot's mean), computed here by hand.
TEST_F(AnalysisTest, MixedValidationSetMatchesAComputationByHandAndTheCommandWritesIt) {
  const analysis::MixedValidationSpec spec =
      analysis::ParseMixedValidation(*protocol_, "validation:1-3,soft_random:8-10", 7).value();
  auto learner = study::StudyLearner::Create(*protocol_, SetFor(*protocol_)).value();
  auto db = store::Database::Open(*db_).value();
  std::vector<store::ParticipantResults> completed;
  std::vector<store::ParticipantResults> all =
      store::LoadParticipantResults(*db, protocol_->study_id, study::StoredStepKinds()).value();
  for (auto& p : all)
    if (p.status == study::ParticipantStatus::kCompleted) completed.push_back(std::move(p));
  ASSERT_EQ(completed.size(), 5u);
  const auto measures =
      analysis::MeasureOnMixedValidation(*protocol_, *learner, completed, spec).value();
  ASSERT_EQ(measures.size(), 5u);
  const learner::TrajectorySet& set = SetFor(*protocol_);
  const double sigma = protocol_->model.sigma;
  for (size_t i = 0; i < completed.size(); ++i) {
    const store::ParticipantResults& p = completed[i];
    ASSERT_EQ(measures[i].participant_id, p.id);
    // (trajectory a, b, level, epsilon, block id) of every answer, in the order answered.
    struct Row {
      int a, b, level;
      double epsilon;
      std::string block;
      int position;
    };
    std::vector<Row> rows;
    auto q = db->Query(
                   "SELECT q.trajectory_a, q.trajectory_b, a.level, q.epsilon, "
                   "json_extract(s.payload_json, '$.query.block.id'), q.block_position "
                   "FROM answers a JOIN queries q ON q.step_id = a.step_id JOIN steps s ON s.id = "
                   "a.step_id WHERE s.participant_id = ? ORDER BY s.step_index",
                   p.id)
                 .value();
    while (q.Step().value())
      rows.push_back({set.IndexOf(q.ColumnText(0)), set.IndexOf(q.ColumnText(1)),
                      static_cast<int>(q.ColumnInt(2)), q.ColumnDouble(3), q.ColumnText(4),
                      static_cast<int>(q.ColumnInt(5))});
    auto of_block = [&](const std::string& id) {
      std::vector<Row> out;
      for (const Row& r : rows)
        if (r.block == id) out.push_back(r);
      return out;
    };
    const auto validation_rows = of_block("validation"), soft_rows = of_block("soft_random");
    ASSERT_EQ(validation_rows.size(), 10u);
    ASSERT_EQ(soft_rows.size(), 10u);
    std::vector<Row> mixed(validation_rows.begin(), validation_rows.begin() + 3);
    mixed.insert(mixed.end(), soft_rows.begin() + 7, soft_rows.end());
    ASSERT_EQ(mixed.size(), 6u);
    EXPECT_DOUBLE_EQ(mixed.back().epsilon, 1.0);  // soft choice
    for (size_t b = 0; b < protocol_->blocks.size(); ++b) {
      const study::Block& block = protocol_->blocks[b];
      if (block.role != study::BlockRole::kLearning) continue;
      const auto learned = of_block(block.id);
      std::vector<learner::Answer> first;
      for (int k = 0; k < 7; ++k) first.push_back({learned[k].a, learned[k].b, learned[k].level});
      const learner::Posterior posterior =
          learner
              ->Replay(study::BlockIndex(static_cast<int>(b)),
                       study::SeedPath{p.seed, study::BlockPosition(learned[0].position)}, first)
              .value();
      // It is the posterior the study had after 7 answers.
      auto snapshot = db->Query(
                            "SELECT mean_w_json FROM posterior_snapshots WHERE participant_id = ? "
                            "AND block_position = ? AND answer_count = 7",
                            p.id, learned[0].position)
                          .value();
      ASSERT_TRUE(snapshot.Step().value());
      const json stored_mean = json::parse(snapshot.ColumnText(0));
      for (int j = 0; j < set.dimension(); ++j)
        EXPECT_NEAR(stored_mean[j].get<double>(), posterior.MeanW()[j], 1e-9);
      double mean = 0.0;
      for (const auto& sample : posterior.samples) {
        double best = -INFINITY, worst = INFINITY;
        for (int t = 0; t < set.size(); ++t) {
          best = std::max(best, set.feature(t).dot(sample.w));
          worst = std::min(worst, set.feature(t).dot(sample.w));
        }
        double product = 1.0;
        for (const Row& r : mixed) {
          const double gap = (set.feature(r.a) - set.feature(r.b)).dot(sample.w);
          const double psi = std::clamp(gap / (sample.alpha * (best - worst)), -1.0, 1.0);
          product *= LevelProbability(r.level, psi, r.epsilon, sigma);
        }
        mean += product / static_cast<double>(posterior.samples.size());
      }
      ASSERT_TRUE(measures[i].validation_log_likelihood.count(static_cast<int>(b)));
      EXPECT_NEAR(measures[i].validation_log_likelihood.at(static_cast<int>(b)), std::log(mean),
                  1e-6)
          << block.id;
    }
  }

  // Mistakes name the part; the command writes the analysis (here, not in a test of its own:
  // ctest runs each test in its own process, which would play the bots again).
  auto field = [&](const std::string& parts, int k) {
    auto spec = analysis::ParseMixedValidation(*protocol_, parts, k);
    return spec.ok() ? std::string("ok") : spec.status().field() + ": " + spec.status().message();
  };
  EXPECT_EQ(field("validation:1-3,soft_random:8-10", 7), "ok");
  EXPECT_NE(field("validation:1-3,nope:1-2", 7).find("mixed-validation: 'nope:1-2': no block"),
            std::string::npos);
  EXPECT_NE(field("validation:0-3", 7).find("the range must be in [1, 10]"), std::string::npos);
  EXPECT_NE(field("validation:3-11", 7).find("the range must be in [1, 10]"), std::string::npos);
  EXPECT_NE(field("validation", 7).find("expected BLOCK:FIRST-LAST"), std::string::npos);
  EXPECT_NE(field("validation:1-3,", 7).find("expected BLOCK:FIRST-LAST"), std::string::npos);
  EXPECT_NE(field("soft_random:6-10", 7).find("are validated on and among its first 7"),
            std::string::npos);
  EXPECT_NE(field("validation:1-3", 11).find("first-answers: k must be in [1, 10]"),
            std::string::npos);
  const std::string out = *dir_ + "/mixed";
  ASSERT_EQ(AnalyzeCommand({"--db", *db_, "--protocol", *protocol_path_, "--out", out,
                            "--mixed-validation", "validation:1-3,soft_random:8-10",
                            "--first-answers", "7"}),
            0);
  const json written = json::parse(std::ifstream(out + "/mixed_validation.json"));
  EXPECT_EQ(written["conditions"].size(), 3u);
  EXPECT_TRUE(std::filesystem::exists(out + "/figure_mixed_validation.svg"));
  EXPECT_EQ(AnalyzeCommand({"--db", *db_, "--protocol", *protocol_path_, "--out", out,
                            "--mixed-validation", "validation:1-3"}),
            2);
}

TEST_F(AnalysisTest, ReplayingTheAnswersGivesTheStoredPosteriorsMeasures) {
  const auto stored = Measure(analysis::PosteriorSource::kStoredOrReplay, true);
  const auto replayed = Measure(analysis::PosteriorSource::kReplay, true);
  ASSERT_EQ(stored.size(), replayed.size());
  int compared = 0;
  for (size_t i = 0; i < stored.size(); ++i) {
    ASSERT_EQ(stored[i].validation_log_likelihood.size(),
              replayed[i].validation_log_likelihood.size());
    for (const auto& [block, ll] : stored[i].validation_log_likelihood) {
      EXPECT_EQ(ll, replayed[i].validation_log_likelihood.at(block));
      ++compared;
    }
  }
  EXPECT_GE(compared, 15);  // the completed ones, and the partial one's finished blocks
}

TEST_F(AnalysisTest, RatingsSurveyAndIncompleteParticipants) {
  const auto completed = Measure(analysis::PosteriorSource::kStoredOrReplay, false);
  const auto everyone = Measure(analysis::PosteriorSource::kStoredOrReplay, true);
  EXPECT_EQ(everyone.size(), 7u);
  EXPECT_EQ(CountRows(*db_, "ratings"), 15 + static_cast<int>(everyone[5].rating.size()));
  for (const auto& m : completed) {
    EXPECT_EQ(m.status, "completed");
    EXPECT_EQ(m.rating.size(), 3u);
    EXPECT_EQ(m.survey.size(), 4u);  // the four Likert questions
    for (const auto& [field, value] : m.survey) {
      EXPECT_GE(value, 1.0);
      EXPECT_LE(value, 5.0);
    }
  }
  // The partial participants: no validation log-likelihood without the whole validation block.
  for (size_t i = 5; i < everyone.size(); ++i) {
    EXPECT_NE(everyone[i].status, "completed");
    EXPECT_TRUE(everyone[i].survey.empty());
  }
  EXPECT_TRUE(everyone[6].rating.empty());

  // Per condition: the summaries are those of the participants' values.
  const analysis::StudyAnalysis result = analysis::Analyze(*protocol_, completed);
  ASSERT_EQ(result.conditions.size(), 3u);
  for (const auto& c : result.conditions) {
    std::vector<double> values;
    for (const auto& m : completed)
      values.push_back(m.validation_log_likelihood.at(c.condition.block_index));
    EXPECT_EQ(c.log_likelihood.n, 5);
    EXPECT_NEAR(c.log_likelihood.mean, analysis::Summarize(values).mean, 1e-12);
  }
  // Three pairs of conditions on two measures, and two survey groups of two fields.
  EXPECT_EQ(result.comparisons.size(), 3u * 2u + 2u);
  for (const auto& c : result.comparisons) {
    EXPECT_EQ(c.test.n_a, 5);
    EXPECT_GE(c.test.p_value, 0.0);
    EXPECT_LE(c.test.p_value, 1.0);
  }
}

TEST_F(AnalysisTest, CommandWritesTheReportFiguresAndTables) {
  const std::string out = *dir_ + "/report";
  ASSERT_EQ(AnalyzeCommand({"--db", *db_, "--protocol", *protocol_path_, "--out", out}), 0);
  std::stringstream html;
  html << std::ifstream(out + "/report.html").rdbuf();
  for (const char* figure :
       {"figure_a_log_likelihood.svg", "figure_b_rating.svg", "figure_c_survey.svg"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + figure)) << figure;
  size_t svgs = 0;
  for (size_t at = html.str().find("<svg"); at != std::string::npos;
       at = html.str().find("<svg", at + 1))
    ++svgs;
  EXPECT_EQ(svgs, 3u);
  EXPECT_NE(html.str().find("Scale - Information Gain"), std::string::npos);
  EXPECT_NE(html.str().find("<h2>t-tests</h2>"), std::string::npos);
  EXPECT_NE(html.str().find("paired t-test</td>"), std::string::npos);  // within participants
  EXPECT_EQ(html.str().find("Welch's t-test</td>"), std::string::npos);
  const json summary = json::parse(std::ifstream(out + "/analysis.json"));
  EXPECT_EQ(summary["participants"], 5);
  EXPECT_EQ(summary["conditions"].size(), 3u);
  std::stringstream csv_stream;
  csv_stream << std::ifstream(out + "/measures.csv").rdbuf();
  const std::string csv = csv_stream.str();
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 5 * 3);

  // A protocol that differs from the served one is refused, naming the file.
  json changed = json::parse(std::ifstream(*protocol_path_));
  changed["study"]["title"] = "changed";
  std::ofstream(*dir_ + "/changed.json") << changed.dump();
  EXPECT_EQ(AnalyzeCommand({"--db", *db_, "--protocol", *dir_ + "/changed.json", "--out", out}), 1);
  EXPECT_EQ(AnalyzeCommand(
                {"--db", *dir_ + "/missing.sqlite3", "--protocol", *protocol_path_, "--out", out}),
            1);
  EXPECT_EQ(AnalyzeCommand({"--db", *db_}), 2);
}

}  // namespace
}  // namespace scalestudy::testing
