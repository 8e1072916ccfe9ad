#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "analysis/analysis_report.h"
#include "analysis/bar_chart_svg.h"
#include "analysis/mixed_validation.h"
#include "analysis/preregistration_check.h"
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
#include "store/protocol_version_store.h"
#include "study/protocol.h"
#include "study/protocol_versions.h"
#include "study/steps/step_type.h"
#include "study/study_files.h"
#include "study/study_learner.h"
#include "study/token.h"

namespace scalestudy {
namespace {

// A protocol version whose participants `analyze` reads, with its own learner.
struct AnalysedVersion {
  int version = 1;
  std::unique_ptr<study::Protocol> protocol;  // on the heap: `learner` refers to it
  std::unique_ptr<study::StudyLearner> learner;
};

struct VersionChoice {
  std::vector<AnalysedVersion> versions;  // the first is the one the analysis is written in
  std::optional<std::string> difference;  // where pooled versions' learning differs
  bool Includes(int version) const {
    for (const auto& v : versions)
      if (v.version == version) return true;
    return false;
  }
};

struct VersionRequest {
  std::optional<int> only;  // --protocol-version
  bool pool = false;        // --pool-versions
  bool include_previews = false;
};

// The study's version that `file` is, and every version named for messages ("1 (sha256 ...)").
struct FileVersion {
  const store::ProtocolVersionRow* row = nullptr;
  std::string known;
};

// An error when `file` is none of `rows`, or when its trajectory set has changed since.
base::StatusOr<FileVersion> FindFileVersion(const std::vector<store::ProtocolVersionRow>& rows,
                                            const study::Protocol& file,
                                            const std::string& file_path,
                                            const learner::TrajectorySet& set) {
  const std::string sha = study::Sha256Hex(file.source_text);
  FileVersion out;
  for (const auto& row : rows) {
    if (row.protocol_sha256 == sha) out.row = &row;
    out.known += (out.known.empty() ? "" : ", ") + std::to_string(row.version) + " (sha256 " +
                 row.protocol_sha256.substr(0, 12) + ")";
  }
  if (!out.row)
    return base::Status::Error(
        file_path + " is none of the protocol versions study '" + file.study_id +
        "' was served with (" + out.known +
        "): use the file it was served with; the export's protocol_versions table holds each "
        "version's text");
  if (out.row->trajectory_set_sha256 &&
      *out.row->trajectory_set_sha256 != study::TrajectorySetSha256(set))
    return base::Status::Error(file_path +
                               ": its trajectory set (features or normalization) "
                               "has changed since the study was served; restore those files");
  return out;
}

// The rows `request` names: `only`, or every version with participants (previews counted when
// asked), else the file's; the file's version first, when it is among them (the report is
// written in its blocks).
base::StatusOr<std::vector<const store::ProtocolVersionRow*>> ChosenRows(
    const std::vector<store::ProtocolVersionRow>& rows, const FileVersion& file,
    const std::string& study_id, const VersionRequest& request) {
  std::vector<const store::ProtocolVersionRow*> chosen;
  for (const auto& row : rows) {
    const std::int64_t counted = row.participants - (request.include_previews ? 0 : row.previews);
    if (request.only ? row.version == *request.only : counted > 0) chosen.push_back(&row);
  }
  if (request.only && chosen.empty())
    return base::Status::InvalidArgument(
        "protocol-version", "study '" + study_id + "' has no version " +
                                std::to_string(*request.only) + " (it has " + file.known + ")");
  if (chosen.empty()) chosen.push_back(file.row);
  std::stable_partition(chosen.begin(), chosen.end(),
                        [&](const auto* row) { return row == file.row; });
  return chosen;
}

// Version `row` with its protocol: the file's, or the stored text (no learner yet).
base::StatusOr<AnalysedVersion> LoadAnalysedVersion(const store::ProtocolVersionRow& row,
                                                    const FileVersion& file_version,
                                                    const study::Protocol& file) {
  AnalysedVersion v;
  v.version = row.version;
  if (&row == file_version.row) {
    v.protocol = std::make_unique<study::Protocol>(file);
  } else {
    auto stored = study::StoredVersionProtocol(file.study_id, row, file.source_dir);
    if (!stored.ok()) return stored.status();
    v.protocol = std::make_unique<study::Protocol>(std::move(stored).value());
  }
  return v;
}

// The versions to analyse: `only`, or every version with participants, refused when their
// learning or validation differs from the file's (study/protocol_versions.h: LearningDifference)
// unless `pool`. `file` must be one of the study's versions.
base::StatusOr<VersionChoice> ChooseVersions(store::Database& db, const study::Protocol& file,
                                             const std::string& file_path,
                                             const learner::TrajectorySet& set,
                                             const VersionRequest& request) {
  auto rows = store::ProtocolVersionStore(db).Versions(file.study_id);
  if (!rows.ok()) return rows.status();
  auto file_version = FindFileVersion(*rows, file, file_path, set);
  if (!file_version.ok()) return file_version.status();
  auto chosen = ChosenRows(*rows, *file_version, file.study_id, request);
  if (!chosen.ok()) return chosen.status();
  VersionChoice choice;
  for (const auto* row : *chosen) {
    auto v = LoadAnalysedVersion(*row, *file_version, file);
    if (!v.ok()) return v.status();
    if (!choice.versions.empty()) {
      if (auto difference =
              study::LearningDifference(*choice.versions.front().protocol, *v->protocol)) {
        const std::string where = "versions " + std::to_string(choice.versions.front().version) +
                                  " and " + std::to_string(v->version) + " differ in " +
                                  *difference;
        if (!request.pool)
          return base::Status::Error(where +
                                     ": analyse one version with --protocol-version N, or pool "
                                     "them anyway with --pool-versions");
        if (!choice.difference) choice.difference = where;
      }
    }
    auto made = study::StudyLearner::Create(*v->protocol, set);
    if (!made.ok()) return made.status();
    v->learner = std::move(made).value();
    choice.versions.push_back(std::move(v).value());
  }
  return choice;
}

struct AnalyzeOptions {
  std::string db_path, protocol_path, out_dir;
  std::optional<int> protocol_version;  // only this version's participants
  bool pool_versions = false, include_incomplete = false, include_previews = false;
  bool include_all = false;      // also the analysis without exclusions (sensitivity)
  std::string preregistration;   // preregistration.md to check the served protocol against
  bool replay = false;           // recompute the posteriors instead of reading the stored samples
  std::vector<double> sigmas;    // --fit-sigma's grid; empty: no fit
  std::string mixed_validation;  // --mixed-validation's text; empty: none
  int first_answers = 0;
};

// The options of `scalestudy analyze`, read into `out`, `fit_sigma` and `protocol_version`.
boost::program_options::options_description AnalyzeOptionsDescription(AnalyzeOptions& out,
                                                                      std::string& fit_sigma,
                                                                      int& protocol_version) {
  namespace po = boost::program_options;
  po::options_description options(
      "scalestudy analyze: the paper's dependent measures (section 6) of a study database - the "
      "validation log-likelihood per learning block, Likert ratings, the post-survey - with mean "
      "and standard error per condition, paired t-tests, SVG figures and an HTML report (safe "
      "while serving)");
  options.add_options()("help,h", "show this help")("db", po::value(&out.db_path),
                                                    "SQLite database")(
      "protocol", po::value(&out.protocol_path),
      "the protocol file the study was served with (for its blocks and trajectory set)")(
      "out", po::value(&out.out_dir), "folder for the files (created if missing)")(
      "protocol-version", po::value(&protocol_version),
      "analyse only the participants of this protocol version (default: every version with "
      "participants, refused when their learning or validation blocks differ)")(
      "pool-versions",
      "analyse protocol versions together even though their learning or validation blocks "
      "differ (each participant measured under their own version; the report says so)")(
      "include-incomplete",
      "also analyse participants who have not completed (their finished "
      "blocks)")("include-previews",
                 "also analyse the preview link's participants (left out by default)")(
      "include-all",
      "also analyse every participant, the exclusion rules not applied: the sensitivity "
      "analysis, beside the main one in the report and in analysis_include_all.json")(
      "preregistration", po::value(&out.preregistration),
      "the preregistration.md that simulate --protocol wrote: the report says 'as "
      "preregistered' when the served protocol has its SHA-256, else lists every deviation")(
      "replay",
      "recompute every posterior from the stored answers instead of reading the "
      "stored samples (a check: the results are the same)")(
      "fit-sigma", po::value(&fit_sigma),
      "FROM:TO:STEP, e.g. 0.05:1.00:0.05: the paper's pilot procedure - for each sigma, one "
      "posterior per participant from all learning answers (of every kind) and the validation "
      "log-likelihood under the same sigma; prints the curve and its argmax, writes "
      "sigma_fit.csv and figure_sigma_fit.svg and adds the figure to the report")(
      "mixed-validation", po::value(&out.mixed_validation),
      "BLOCK:FIRST-LAST,...: a validation set of named answers from several blocks (the paper's "
      "appendix: validation:1-3,soft_random:8-10), scored under each learning block's posterior "
      "from its first --first-answers K answers; writes mixed_validation.json and "
      "figure_mixed_validation.svg")("first-answers", po::value(&out.first_answers),
                                     "K for --mixed-validation (the appendix: 7)");
  return options;
}

// The command line into `out`; an exit code when the command stops here (--help: 0; a usage
// error: 2, said on stderr).
std::optional<int> ReadAnalyzeOptions(const std::vector<std::string>& args, AnalyzeOptions& out) {
  std::string fit_sigma;
  int protocol_version = 0;
  const auto options = AnalyzeOptionsDescription(out, fit_sigma, protocol_version);
  boost::program_options::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy analyze")) return *exit_code;
  if (vm.count("protocol-version")) out.protocol_version = protocol_version;
  out.pool_versions = vm.count("pool-versions") > 0;
  out.include_incomplete = vm.count("include-incomplete") > 0;
  out.include_previews = vm.count("include-previews") > 0;
  out.include_all = vm.count("include-all") > 0;
  out.replay = vm.count("replay") > 0;
  if (out.db_path.empty() || out.protocol_path.empty() || out.out_dir.empty())
    return CommandError("analyze", "--db FILE, --protocol FILE and --out DIR are required", 2);
  if (!store::IsPostgresTarget(out.db_path) && !std::filesystem::is_regular_file(out.db_path))
    return CommandError("analyze", out.db_path + ": no such database");
  if (!out.mixed_validation.empty() && out.first_answers == 0)
    return CommandError(
        "analyze",
        "--mixed-validation needs --first-answers K (the answers each posterior learns from)", 2);
  if (!fit_sigma.empty()) {
    auto grid = analysis::ParseSigmaGrid(fit_sigma);
    if (!grid.ok()) return CommandError("analyze", "--fit-sigma: " + grid.status().message(), 2);
    out.sigmas = std::move(grid).value();
  }
  return std::nullopt;
}

// The exclusion rules analyze applies: the protocol's (previews only without an analysis
// section), previews kept with --include-previews.
study::ExclusionRules ExclusionRulesOf(const study::Protocol& protocol,
                                       const AnalyzeOptions& options) {
  study::ExclusionRules rules =
      protocol.analysis ? protocol.analysis->exclusions : study::ExclusionRules{};
  if (options.include_previews) rules.previews = false;
  return rules;
}

// The dependent measures of every chosen version's participants (previews included, for the
// exclusion rules), in participant order.
base::StatusOr<std::vector<analysis::ParticipantMeasures>> MeasureVersions(
    store::Database& db, const VersionChoice& choice, const AnalyzeOptions& options) {
  std::vector<analysis::ParticipantMeasures> measured_all;
  for (const auto& version : choice.versions) {
    auto measures = analysis::MeasureStudy(
        db, *version.protocol, *version.learner,
        options.replay ? analysis::PosteriorSource::kReplay
                       : analysis::PosteriorSource::kStoredOrReplay,
        options.include_incomplete, /*include_previews=*/true, version.version);
    if (!measures.ok()) return measures.status();
    for (auto& m : *measures) measured_all.push_back(std::move(m));
  }
  std::sort(measured_all.begin(), measured_all.end(),
            [](const auto& a, const auto& b) { return a.participant_id < b.participant_id; });
  return measured_all;
}

// The study analysed: every participant when `rules` is null, else those the rules leave.
analysis::StudyAnalysis AnalyseVersions(const VersionChoice& choice,
                                        std::vector<analysis::ParticipantMeasures> measured,
                                        const study::ExclusionRules* rules) {
  std::vector<int> versions;
  for (const auto& version : choice.versions) versions.push_back(version.version);
  return analysis::AnalyzeAfterExclusions(*choice.versions.front().protocol, std::move(measured),
                                          rules, std::move(versions), choice.difference);
}

// The participants the extra analyses read: the completed ones (all with --include-incomplete)
// of the chosen versions, previews only with --include-previews, none of `excluded`.
base::StatusOr<std::vector<store::ParticipantResults>> ChosenParticipants(
    store::Database& db, const std::string& study_id, const VersionChoice& choice,
    const AnalyzeOptions& options, const std::vector<analysis::Exclusion>& excluded) {
  auto all = store::LoadParticipantResults(db, study_id, study::StoredStepKinds());
  if (!all.ok()) return all.status();
  std::vector<store::ParticipantResults> chosen;
  for (auto& p : *all) {
    if (p.preview && !options.include_previews) continue;
    if (std::any_of(excluded.begin(), excluded.end(),
                    [&](const analysis::Exclusion& e) { return e.participant_id == p.id; }))
      continue;
    if (!choice.Includes(p.protocol_version)) continue;
    if (p.status == study::ParticipantStatus::kCompleted || options.include_incomplete)
      chosen.push_back(std::move(p));
  }
  return chosen;
}

// --mixed-validation (its parsed `spec`): its analysis, printed, and its figure added to
// `figures`.
base::StatusOr<analysis::StudyAnalysis> MixedValidation(
    const study::Protocol& protocol, const study::StudyLearner& learner,
    const std::vector<store::ParticipantResults>& participants,
    const analysis::MixedValidationSpec& spec, const AnalyzeOptions& options,
    std::vector<analysis::Figure>& figures) {
  auto measured = analysis::MeasureOnMixedValidation(protocol, learner, participants, spec);
  if (!measured.ok()) return measured.status();
  analysis::StudyAnalysis mixed = analysis::Analyze(protocol, std::move(measured).value());
  analysis::BarChart chart{"Mixed validation set (" + options.mixed_validation + "), first " +
                               std::to_string(options.first_answers) + " answers",
                           "log P(D_validation | D)",
                           {},
                           std::nullopt,
                           std::nullopt};
  for (const auto& c : mixed.conditions) {
    chart.bars.push_back(
        {c.condition.label, c.log_likelihood.mean, c.log_likelihood.standard_error});
    std::cout << "mixed validation: " << c.condition.label << " " << c.log_likelihood.mean << " +- "
              << c.log_likelihood.standard_error << " (n = " << c.log_likelihood.n << ")\n";
  }
  figures.push_back({"figure_mixed_validation.svg", analysis::BarChartSvg(chart)});
  return mixed;
}

// --fit-sigma: the curve, printed, and its figure added to `figures`.
base::StatusOr<analysis::SigmaFit> SigmaFitOf(
    const study::Protocol& protocol, const learner::TrajectorySet& set,
    const std::vector<store::ParticipantResults>& participants, const AnalyzeOptions& options,
    std::vector<analysis::Figure>& figures) {
  auto fit =
      analysis::FitSigma(protocol, set, participants, options.sigmas, protocol.model.sampler);
  if (!fit.ok()) return fit.status();
  std::cout << "sigma\tvalidation_log_likelihood\n";
  for (const auto& point : fit->curve)
    std::cout << point.sigma << "\t" << point.log_likelihood << "\n";
  std::cout << "best sigma: " << fit->best_sigma << " (" << fit->participants << " participants)\n";
  figures.push_back({"figure_sigma_fit.svg", analysis::SigmaFitSvg(*fit)});
  return fit;
}

// The preregistration at `path` against the protocol versions of `choice`.
base::StatusOr<analysis::PreregistrationCheck> CheckAgainstPreregistration(
    const std::string& path, const VersionChoice& choice, int analysed) {
  std::ifstream in(path);
  if (!in) return base::Status::Error(path + ": cannot open the preregistration");
  std::stringstream text;
  text << in.rdbuf();
  auto plan = analysis::ParsePreregistration(text.str());
  if (!plan.ok()) return base::Status::Error(path + ": " + plan.status().message());
  std::vector<analysis::ServedVersion> served;
  for (const auto& v : choice.versions)
    served.push_back(
        {v.version, study::Sha256Hex(v.protocol->source_text), v.protocol->source_text});
  return analysis::CheckPreregistration(path, *plan, served, analysed);
}

// The exclusions and the planned comparisons' results, on stderr and stdout.
void SayExclusionsAndPlan(const analysis::StudyAnalysis& result) {
  std::cerr << "excluded " << result.excluded.size() << " of "
            << result.participants_before_exclusions << " participants\n";
  for (const auto& e : result.excluded) {
    std::cerr << "  participant " << e.participant_id;
    for (const auto& r : e.reasons) std::cerr << (&r == &e.reasons.front() ? ": " : "; ") << r;
    std::cerr << "\n";
  }
  if (result.preregistration) {
    if (result.preregistration->as_preregistered)
      std::cout << "as preregistered (" << result.preregistration->file << ")\n";
    for (const auto& d : result.preregistration->deviations)
      std::cout << "deviation from the preregistration: " << d << "\n";
  }
  for (const auto& r : result.planned)
    std::cout << "planned " << r.plan.id << " (" << study::ToString(r.plan.sided)
              << "): p = " << r.p_value << ", adjusted " << r.p_adjusted << ": "
              << (r.significant ? "supported" : "not supported") << "\n";
}

// Every file of the analysis into the output folder; false (said on stderr) when one fails.
bool WriteAnalysis(const std::string& out_dir, const analysis::StudyAnalysis& result,
                   const analysis::StudyAnalysis* everyone, const study::Protocol& protocol,
                   const std::optional<analysis::StudyAnalysis>& mixed,
                   const std::optional<analysis::SigmaFit>& sigma_fit,
                   const std::vector<analysis::Figure>& figures) {
  auto write = [&](const std::string& name, auto&& body) {
    return WriteOutputFile("scalestudy analyze", (std::filesystem::path(out_dir) / name).string(),
                           body);
  };
  bool ok = write("analysis.json", [&](std::ostream& out) {
    out << analysis::AnalysisJson(result).dump(2) << "\n";
  });
  if (everyone)
    ok = ok && write("analysis_include_all.json", [&](std::ostream& out) {
           out << analysis::AnalysisJson(*everyone).dump(2) << "\n";
         });
  ok = ok && write("measures.csv", [&](std::ostream& out) {
         exporting::WriteCsv(analysis::MeasuresTable(result), out, false);
       });
  ok = ok && write("survey.csv", [&](std::ostream& out) {
         exporting::WriteCsv(analysis::SurveyTable(result, protocol), out, false);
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
  return ok && write("report.html", [&](std::ostream& out) {
           out << analysis::ReportHtml(result, figures, everyone);
         });
}

// The analysed study: its database, its trajectory set (the learners refer to it) and the
// protocol versions chosen.
struct AnalysedStudy {
  std::unique_ptr<store::Database> db;
  std::unique_ptr<learner::TrajectorySet> set;
  VersionChoice choice;
};

// Opens the database and chooses the versions; an exit code (said) when that fails.
std::optional<int> OpenAnalysedStudy(const AnalyzeOptions& o, AnalysedStudy& out) {
  auto file_protocol = study::LoadProtocol(o.protocol_path);
  if (!file_protocol.ok()) return CommandError("analyze", file_protocol.status().message());
  auto db = store::Database::Open(o.db_path, store::DatabaseOptions{.create = false});
  if (!db.ok()) return CommandError("analyze", db.status().message());
  out.db = std::move(db).value();
  if (base::Status s = store::CheckSchemaCurrent(*out.db); !s.ok())
    return CommandError("analyze", s.message());
  auto stored = store::AdminStore(*out.db).StoredProtocolSha256(file_protocol->study_id);
  if (!stored.ok()) return CommandError("analyze", o.db_path + ": " + stored.status().message());
  if (!stored->has_value())
    return CommandError("analyze", o.db_path + " has no study '" + file_protocol->study_id +
                                       "' (the id in " + o.protocol_path + ")");
  auto set = study::LoadTrajectories(*file_protocol);
  if (!set.ok()) return CommandError("analyze", o.protocol_path + ": " + set.status().message());
  out.set = std::make_unique<learner::TrajectorySet>(std::move(set).value());
  auto choice = ChooseVersions(*out.db, *file_protocol, o.protocol_path, *out.set,
                               {.only = o.protocol_version,
                                .pool = o.pool_versions,
                                .include_previews = o.include_previews});
  if (!choice.ok())
    return CommandError("analyze", choice.status().message(),
                        choice.status().field().empty() ? 1 : 2);
  out.choice = std::move(choice).value();
  return std::nullopt;
}

// --mixed-validation and --fit-sigma, when asked for, their figures added to `figures`.
struct ExtraAnalyses {
  std::optional<analysis::StudyAnalysis> mixed;
  std::optional<analysis::SigmaFit> sigma_fit;
};

std::optional<int> RunExtraAnalyses(const AnalysedStudy& study, const AnalyzeOptions& o,
                                    const std::vector<analysis::Exclusion>& excluded,
                                    std::vector<analysis::Figure>& figures, ExtraAnalyses& out) {
  const study::Protocol& protocol = *study.choice.versions.front().protocol;
  std::optional<analysis::MixedValidationSpec> spec;
  if (!o.mixed_validation.empty()) {
    auto parsed = analysis::ParseMixedValidation(protocol, o.mixed_validation, o.first_answers);
    if (!parsed.ok())
      return CommandError("analyze",
                          "--" + parsed.status().field() + ": " + parsed.status().message(), 2);
    spec = std::move(parsed).value();
  }
  if (!spec && o.sigmas.empty()) return std::nullopt;
  // The participants both extra analyses read, loaded once.
  auto chosen = ChosenParticipants(*study.db, protocol.study_id, study.choice, o, excluded);
  if (!chosen.ok()) return CommandError("analyze", o.db_path + ": " + chosen.status().message());
  if (spec) {
    auto measured = MixedValidation(protocol, *study.choice.versions.front().learner, *chosen,
                                    *spec, o, figures);
    if (!measured.ok())
      return CommandError("analyze", o.db_path + ": " + measured.status().message());
    out.mixed = std::move(measured).value();
  }
  if (!o.sigmas.empty()) {
    auto fit = SigmaFitOf(protocol, *study.set, *chosen, o, figures);
    if (!fit.ok()) return CommandError("analyze", fit.status().message());
    out.sigma_fit = std::move(fit).value();
  }
  return std::nullopt;
}

// The study's protocol versions chosen, measured, the extra analyses run, and the files written.
int RunAnalyze(const AnalyzeOptions& o) {
  AnalysedStudy study;
  if (auto exit_code = OpenAnalysedStudy(o, study)) return *exit_code;
  const VersionChoice& choice = study.choice;
  const study::Protocol& protocol = *choice.versions.front().protocol;
  auto measured = MeasureVersions(*study.db, choice, o);
  if (!measured.ok())
    return CommandError("analyze", o.db_path + ": " + measured.status().message());
  std::optional<analysis::StudyAnalysis> everyone;  // --include-all
  if (o.include_all) everyone = AnalyseVersions(choice, *measured, nullptr);
  const study::ExclusionRules rules = ExclusionRulesOf(protocol, o);
  analysis::StudyAnalysis result = AnalyseVersions(choice, std::move(measured).value(), &rules);
  if (!o.preregistration.empty()) {
    auto check = CheckAgainstPreregistration(o.preregistration, choice,
                                             static_cast<int>(result.participants.size()));
    if (!check.ok()) return CommandError("analyze", check.status().message());
    result.preregistration = *check;
    if (everyone) everyone->preregistration = *check;
  }
  SayExclusionsAndPlan(result);
  if (choice.difference) std::cerr << "scalestudy analyze: pooling " << *choice.difference << "\n";

  std::error_code error;
  std::filesystem::create_directories(o.out_dir, error);
  if (error) return CommandError("analyze", o.out_dir + ": " + error.message());
  auto figures = analysis::AnalysisFigures(result);
  ExtraAnalyses extra;
  if (auto exit_code = RunExtraAnalyses(study, o, result.excluded, figures, extra))
    return *exit_code;
  if (!WriteAnalysis(o.out_dir, result, everyone ? &*everyone : nullptr, protocol, extra.mixed,
                     extra.sigma_fit, figures))
    return 1;
  std::cerr << "analysed " << result.participants.size() << " participants of study '"
            << result.study_id << "'\n";
  return 0;
}

}  // namespace

int AnalyzeCommand(const std::vector<std::string>& args) {
  AnalyzeOptions options;
  if (auto exit_code = ReadAnalyzeOptions(args, options)) return *exit_code;
  return RunAnalyze(options);
}

}  // namespace scalestudy
