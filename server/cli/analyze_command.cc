#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include "analysis/analysis_report.h"
#include "analysis/bar_chart_svg.h"
#include "analysis/mixed_validation.h"
#include "analysis/sigma_fit.h"
#include "analysis/study_analysis.h"
#include "analysis/study_measures.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "cli/output_file.h"
#include "export/table_formats.h"
#include "learner/trajectory_set.h"
#include "store/admin_store.h"
#include "store/database.h"
#include "store/migrations.h"
#include "study/protocol.h"
#include "study/study_files.h"
#include "study/study_learner.h"
#include "study/token.h"

namespace scalestudy {

int AnalyzeCommand(const std::vector<std::string>& args) {
  namespace po = boost::program_options;
  std::string db_path, protocol_path, out_dir, fit_sigma, mixed_validation;
  int first_answers = 0;
  po::options_description options(
      "scalestudy analyze: the paper's dependent measures (section 6) of a study database - the "
      "validation log-likelihood per learning block, Likert ratings, the post-survey - with mean "
      "and standard error per condition, paired t-tests, SVG figures and an HTML report (safe "
      "while serving)");
  options.add_options()("help,h", "show this help")("db", po::value(&db_path), "SQLite database")(
      "protocol", po::value(&protocol_path),
      "the protocol file the study was served with (for its blocks and trajectory set)")(
      "out", po::value(&out_dir), "folder for the files (created if missing)")(
      "include-incomplete",
      "also analyse participants who have not completed (their finished "
      "blocks)")("include-previews",
                 "also analyse the preview link's participants (left out by default)")(
      "replay",
      "recompute every posterior from the stored answers instead of reading the "
      "stored samples (a check: the results are the same)")(
      "fit-sigma", po::value(&fit_sigma),
      "FROM:TO:STEP, e.g. 0.05:1.00:0.05: the paper's pilot procedure - for each sigma, one "
      "posterior per participant from all learning answers (of every kind) and the validation "
      "log-likelihood under the same sigma; prints the curve and its argmax, writes "
      "sigma_fit.csv and figure_sigma_fit.svg and adds the figure to the report")(
      "mixed-validation", po::value(&mixed_validation),
      "BLOCK:FIRST-LAST,...: a validation set of named answers from several blocks (the paper's "
      "appendix: validation:1-3,soft_random:8-10), scored under each learning block's posterior "
      "from its first --first-answers K answers; writes mixed_validation.json and "
      "figure_mixed_validation.svg")("first-answers", po::value(&first_answers),
                                     "K for --mixed-validation (the appendix: 7)");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy analyze")) return *exit_code;
  auto fail = [](const std::string& message, int code = 1) {
    std::cerr << "scalestudy analyze: " << message << "\n";
    return code;
  };
  if (db_path.empty() || protocol_path.empty() || out_dir.empty())
    return fail("--db FILE, --protocol FILE and --out DIR are required", 2);
  if (!store::IsPostgresTarget(db_path) && !std::filesystem::is_regular_file(db_path))
    return fail(db_path + ": no such database");
  if (!mixed_validation.empty() && first_answers == 0)
    return fail(
        "--mixed-validation needs --first-answers K (the answers each posterior learns from)", 2);
  std::vector<double> sigmas;
  if (!fit_sigma.empty()) {
    auto grid = analysis::ParseSigmaGrid(fit_sigma);
    if (!grid.ok()) return fail("--fit-sigma: " + grid.status().message(), 2);
    sigmas = std::move(grid).value();
  }
  auto protocol = study::LoadProtocol(protocol_path);
  if (!protocol.ok()) return fail(protocol.status().message());
  auto db = store::Database::Open(db_path, store::DatabaseOptions{.create = false});
  if (!db.ok()) return fail(db.status().message());
  if (base::Status s = store::CheckSchemaCurrent(**db); !s.ok()) return fail(s.message());
  auto stored = store::AdminStore(**db).StoredProtocolSha256(protocol->study_id);
  if (!stored.ok()) return fail(db_path + ": " + stored.status().message());
  if (!stored->has_value())
    return fail(db_path + " has no study '" + protocol->study_id + "' (the id in " + protocol_path +
                ")");
  if (**stored != study::Sha256Hex(protocol->source_text))
    return fail(protocol_path + " is not the protocol study '" + protocol->study_id +
                "' was served with (it has changed since); use that file");
  auto set = study::LoadTrajectories(*protocol);
  if (!set.ok()) return fail(protocol_path + ": " + set.status().message());
  auto learner = study::StudyLearner::Create(*protocol, *set);
  if (!learner.ok()) return fail(learner.status().message());
  auto measures =
      analysis::MeasureStudy(**db, *protocol, **learner,
                             vm.count("replay") ? analysis::PosteriorSource::kReplay
                                                : analysis::PosteriorSource::kStoredOrReplay,
                             vm.count("include-incomplete") > 0, vm.count("include-previews") > 0);
  if (!measures.ok()) return fail(db_path + ": " + measures.status().message());
  const analysis::StudyAnalysis result = analysis::Analyze(*protocol, std::move(measures).value());

  std::error_code error;
  std::filesystem::create_directories(out_dir, error);
  if (error) return fail(out_dir + ": " + error.message());
  auto write = [&](const std::string& name, auto&& body) {
    return WriteOutputFile("scalestudy analyze", out_dir + "/" + name, body);
  };
  auto figures = analysis::AnalysisFigures(result);
  // The participants the extra analyses read: the completed ones, or all with
  // --include-incomplete.
  auto chosen_participants = [&]() -> base::StatusOr<std::vector<store::ParticipantResults>> {
    auto all = store::LoadParticipantResults(**db, protocol->study_id);
    if (!all.ok()) return all.status();
    std::vector<store::ParticipantResults> chosen;
    for (auto& p : *all) {
      if (p.preview && !vm.count("include-previews")) continue;
      if (p.status == study::ParticipantStatus::kCompleted || vm.count("include-incomplete"))
        chosen.push_back(std::move(p));
    }
    return chosen;
  };
  std::optional<analysis::StudyAnalysis> mixed;
  if (!mixed_validation.empty()) {
    auto spec = analysis::ParseMixedValidation(*protocol, mixed_validation, first_answers);
    if (!spec.ok()) return fail("--" + spec.status().field() + ": " + spec.status().message(), 2);
    auto chosen = chosen_participants();
    if (!chosen.ok()) return fail(db_path + ": " + chosen.status().message());
    auto measured = analysis::MeasureOnMixedValidation(*protocol, **learner, *chosen, *spec);
    if (!measured.ok()) return fail(db_path + ": " + measured.status().message());
    mixed = analysis::Analyze(*protocol, std::move(measured).value());
    analysis::BarChart chart{"Mixed validation set (" + mixed_validation + "), first " +
                                 std::to_string(first_answers) + " answers",
                             "log P(D_validation | D)",
                             {},
                             std::nullopt,
                             std::nullopt};
    for (const auto& c : mixed->conditions) {
      chart.bars.push_back(
          {c.condition.label, c.log_likelihood.mean, c.log_likelihood.standard_error});
      std::cout << "mixed validation: " << c.condition.label << " " << c.log_likelihood.mean
                << " +- " << c.log_likelihood.standard_error << " (n = " << c.log_likelihood.n
                << ")\n";
    }
    figures.push_back({"figure_mixed_validation.svg", analysis::BarChartSvg(chart)});
  }
  std::optional<analysis::SigmaFit> sigma_fit;
  if (!sigmas.empty()) {
    auto fitted = chosen_participants();
    if (!fitted.ok()) return fail(db_path + ": " + fitted.status().message());
    auto fit = analysis::FitSigma(*protocol, *set, *fitted, sigmas, protocol->model.sampler);
    if (!fit.ok()) return fail(fit.status().message());
    sigma_fit = std::move(fit).value();
    std::cout << "sigma\tvalidation_log_likelihood\n";
    for (const auto& point : sigma_fit->curve)
      std::cout << point.sigma << "\t" << point.log_likelihood << "\n";
    std::cout << "best sigma: " << sigma_fit->best_sigma << " (" << sigma_fit->participants
              << " participants)\n";
    figures.push_back({"figure_sigma_fit.svg", analysis::SigmaFitSvg(*sigma_fit)});
  }
  bool ok = write("analysis.json", [&](std::ostream& out) {
    out << analysis::AnalysisJson(result).dump(2) << "\n";
  });
  ok = ok && write("measures.csv", [&](std::ostream& out) {
         exporting::WriteCsv(analysis::MeasuresTable(result), out, false);
       });
  ok = ok && write("survey.csv", [&](std::ostream& out) {
         exporting::WriteCsv(analysis::SurveyTable(result, *protocol), out, false);
       });
  if (mixed) {
    ok = ok && write("mixed_validation.json", [&](std::ostream& out) {
           out << analysis::AnalysisJson(*mixed).dump(2) << "\n";
         });
  }
  if (sigma_fit) {
    ok = ok && write("sigma_fit.csv", [&](std::ostream& out) {
           out << "sigma,validation_log_likelihood\n";
           out.precision(17);
           for (const auto& point : sigma_fit->curve)
             out << point.sigma << "," << point.log_likelihood << "\n";
         });
  }
  for (const auto& f : figures)
    ok = ok && write(f.file_name, [&](std::ostream& out) { out << f.svg; });
  ok = ok && write("report.html",
                   [&](std::ostream& out) { out << analysis::ReportHtml(result, figures); });
  if (!ok) return 1;
  std::cerr << "analysed " << result.participants.size() << " participants of study '"
            << result.study_id << "'\n";
  return 0;
}

}  // namespace scalestudy
