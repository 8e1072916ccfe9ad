#include <algorithm>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/options.h"
#include "cli/output_file.h"
#include "cli/study_choice.h"
#include "export/codebook.h"
#include "export/table_formats.h"
#include "store/database.h"
#include "store/study_export.h"
#include "study/steps/step_type.h"

namespace scalestudy {
namespace {

// What `scalestudy export` runs, read from its command line.
struct ExportOptions {
  std::string db_path, out_dir, study_id;
  std::string format = "csv";  // or json
  bool bom = false;            // CSV files start with a UTF-8 byte-order mark (for Excel)
};

std::optional<int> ReadExportOptions(const std::vector<std::string>& args, ExportOptions& out) {
  namespace po = boost::program_options;
  po::options_description options(
      "scalestudy export: a study database's data as CSV or JSON files, with codebook.md and "
      "dataset_description.json describing every column (safe while serving)");
  options.add_options()("help,h", "show this help")("db", po::value(&out.db_path),
                                                    "SQLite database")(
      "study", po::value(&out.study_id),
      "the study to export (required when the database holds more than one)")(
      "format", po::value(&out.format)->default_value(out.format), "csv or json")(
      "out", po::value(&out.out_dir), "folder for the files (created if missing)")(
      "bom", po::bool_switch(&out.bom), "start CSV files with a UTF-8 byte-order mark (for Excel)");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy export")) return exit_code;
  if (out.db_path.empty() || out.out_dir.empty())
    return CommandError("export", "--db FILE and --out DIR are required", 2);
  if (out.format != "csv" && out.format != "json")
    return CommandError("export", "--format must be csv or json", 2);
  return std::nullopt;
}

// Today's date (UTC) as the files' names carry it: 2026-12-21.
std::string TodayUtc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char date[16];
  std::strftime(date, sizeof(date), "%Y-%m-%d", &tm);
  return date;
}

// Writes `tables` as <file_prefix><table>.csv (or <file_prefix>all.json) into `dir`, with the data
// dictionary beside the data, named like it (two studies may share a folder):
// <file_prefix>codebook.md and <file_prefix>dataset_description.json.
bool WriteExportFiles(const std::vector<store::Table>& tables, const store::StepKinds& kinds,
                      const ExportOptions& options, const std::string& file_prefix) {
  const std::string prefix = (std::filesystem::path(options.out_dir) / file_prefix).string();
  auto write = [](const std::string& path, auto&& body) {
    return WriteOutputFile("scalestudy export", path, body);
  };
  const bool json = options.format == "json";
  const bool described = write(prefix + "codebook.md",
                               [&](std::ostream& out) {
                                 out << exporting::CodebookMarkdown(
                                     tables,
                                     [&](const std::string& table) {
                                       return json ? file_prefix + "all.json (\"" + table + "\")"
                                                   : file_prefix + table + ".csv";
                                     },
                                     kinds);
                               }) &&
                         write(prefix + "dataset_description.json", [&](std::ostream& out) {
                           out << exporting::DatasetDescription(tables).dump(2) << "\n";
                         });
  if (!described) return false;
  if (json)
    return write(prefix + "all.json",
                 [&](std::ostream& out) { out << exporting::TablesJson(tables).dump(2) << "\n"; });
  for (const auto& table : tables) {
    const bool ok = write(prefix + table.name + ".csv",
                          [&](std::ostream& out) { exporting::WriteCsv(table, out, options.bom); });
    if (!ok) return false;
  }
  return true;
}

int RunExport(const ExportOptions& options) {
  const std::string& db_path = options.db_path;
  if (!store::IsPostgresTarget(db_path) && !std::filesystem::is_regular_file(db_path))
    return CommandError("export", db_path + ": no such database");
  auto db = store::Database::Open(db_path, store::DatabaseOptions{.create = false});
  if (!db.ok()) return CommandError("export", db.status().message());
  auto study = ChooseStudy(**db, options.study_id);
  if (!study.ok())
    return CommandError("export", study.status().message(),
                        study.status().code() == base::StatusCode::kInvalidArgument ? 2 : 1);
  const store::StepKinds kinds = study::StoredStepKinds();
  auto tables = store::ExportAll(**db, *study, kinds);
  if (!tables.ok()) return CommandError("export", db_path + ": " + tables.status().message());
  exporting::InsertWideTable(*tables, kinds);
  std::error_code error;
  std::filesystem::create_directories(options.out_dir, error);
  if (error) return CommandError("export", options.out_dir + ": " + error.message());
  return WriteExportFiles(*tables, kinds, options, *study + "_" + TodayUtc() + "_") ? 0 : 1;
}

}  // namespace

int ExportCommand(const std::vector<std::string>& args) {
  ExportOptions options;
  if (auto exit_code = ReadExportOptions(args, options)) return *exit_code;
  return RunExport(options);
}

}  // namespace scalestudy
