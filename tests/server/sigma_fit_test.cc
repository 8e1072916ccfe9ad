// The paper's pilot procedure (appendix "Choice of sigma in the User Studies") as `scalestudy
// analyze --fit-sigma`: simulated pilot participants of the shipped fetch_pilot.json, answering
// with the paper's user model at sigma = 0.35 through the server, give back a sigma near 0.35.
#include "analysis/sigma_fit.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bot/study_bot.h"
#include "cli/commands.h"
#include "store/database.h"
#include "store/study_results.h"
#include "study/steps/step_type.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

constexpr double kTrueSigma = 0.35;

TEST(SigmaGridTest, ReadsFromToStepAndNamesWhatIsWrong) {
  const std::vector<double> grid = analysis::ParseSigmaGrid("0.05:1.00:0.05").value();
  ASSERT_EQ(grid.size(), 20u);
  EXPECT_DOUBLE_EQ(grid.front(), 0.05);
  EXPECT_NEAR(grid.back(), 1.0, 1e-12);
  EXPECT_EQ(analysis::ParseSigmaGrid("0.3:0.3:0.1").value(), std::vector<double>{0.3});
  for (const char* bad : {"0.05:1", "a:1:0.1", "0.5:0.1:0.1", "0:1:0.1", "0.1:1:0", "0.1:1:-1",
                          "0.1:200:1", "0.001:100:0.00001", "0.1:1:0.1:2", ""}) {
    auto parsed = analysis::ParseSigmaGrid(bad);
    EXPECT_FALSE(parsed.ok()) << bad;
    if (!parsed.ok()) {
      EXPECT_EQ(parsed.status().field(), "fit-sigma") << bad;
    }
  }
}

class SigmaFitTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(TempDir("sigma_fit"));
    db_ = new std::string(*dir_ + "/pilot.sqlite3");
    const json text = ProtocolServedFrom("fetch_pilot", *dir_);  // so the command can read it
    protocol_path_ = new std::string(*dir_ + "/fetch_pilot.json");
    std::ofstream(*protocol_path_) << text.dump(2);
    protocol_ = new study::Protocol(study::LoadProtocol(*protocol_path_).value());
    TestServer server(*protocol_, *db_, *dir_);
    bot::BotOptions options{server.url(), protocol_->study_id, 20, 2, 35};
    options.sigma = kTrueSigma;  // the paper's user model: hidden w*, alpha* and this noise
    ASSERT_EQ(bot::RunBots(options, SetFor(*protocol_)).completed, 20);
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete db_;
    delete protocol_path_;
    delete protocol_;
  }

  static analysis::SigmaFit Fit(int participants, const std::vector<double>& sigmas) {
    auto db = store::Database::Open(*db_).value();
    auto all =
        store::LoadParticipantResults(*db, protocol_->study_id, study::StoredStepKinds()).value();
    all.resize(static_cast<size_t>(participants));
    // A shorter chain than the study's (M = 100 of 2500 steps): the curve, not the last digit.
    learner::SamplerOptions sampler = protocol_->model.sampler;
    sampler.num_samples = 100;
    sampler.burn_in = 500;
    sampler.thinning = 20;
    analysis::SigmaFit fit =
        analysis::FitSigma(*protocol_, SetFor(*protocol_), all, sigmas, sampler).value();
    std::ostringstream curve;
    for (const auto& point : fit.curve) curve << point.sigma << " " << point.log_likelihood << "; ";
    std::cout << participants << " participants: " << curve.str() << "best " << fit.best_sigma
              << "\n";
    return fit;
  }

  static std::string* dir_;
  static std::string* db_;
  static std::string* protocol_path_;
  static study::Protocol* protocol_;
};
std::string* SigmaFitTest::dir_ = nullptr;
std::string* SigmaFitTest::db_ = nullptr;
std::string* SigmaFitTest::protocol_path_ = nullptr;
study::Protocol* SigmaFitTest::protocol_ = nullptr;

TEST_F(SigmaFitTest, PilotParticipantsGiveBackTheirSigmaThroughTheCommand) {
  const analysis::SigmaFit fit = Fit(20, analysis::ParseSigmaGrid("0.1:0.8:0.05").value());
  EXPECT_EQ(fit.participants, 20);
  ASSERT_EQ(fit.curve.size(), 15u);
  EXPECT_NEAR(fit.best_sigma, kTrueSigma, 0.1);
  // Too little noise is much worse than the truth: answers far from psi are then unlikely.
  EXPECT_LT(fit.curve.front().log_likelihood + 10, fit.curve[5].log_likelihood);

  // Three, as in the paper's pilot: a flatter curve (its points are printed above).
  const analysis::SigmaFit three = Fit(3, analysis::ParseSigmaGrid("0.1:0.8:0.05").value());
  EXPECT_EQ(three.participants, 3);
  for (const auto& point : three.curve) EXPECT_TRUE(std::isfinite(point.log_likelihood));

  // The command (one test with the fits above: ctest runs each test in its own process, which
  // would play the 20 participants again).
  const std::string out = *dir_ + "/analysis";
  ASSERT_EQ(AnalyzeCommand({"--db", *db_, "--protocol", *protocol_path_, "--out", out,
                            "--fit-sigma", "0.2:0.5:0.1"}),
            0);
  std::ifstream csv(out + "/sigma_fit.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "sigma,validation_log_likelihood");
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 4);
  std::stringstream report;
  report << std::ifstream(out + "/report.html").rdbuf();
  EXPECT_NE(report.str().find("Validation log-likelihood by sigma"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(out + "/figure_sigma_fit.svg"));
  EXPECT_EQ(AnalyzeCommand({"--db", *db_, "--protocol", *protocol_path_, "--out", out,
                            "--fit-sigma", "0.5:0.1"}),
            2);
}

}  // namespace
}  // namespace scalestudy::testing
