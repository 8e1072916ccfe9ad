#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/options.h"
#include "store/sqlite_database.h"

namespace scalestudy {
namespace {

// What `scalestudy backup` runs, read from its command line.
struct BackupOptions {
  std::string db_path, out_path;
  std::string secret_path;  // default: <db>.secret
};

std::optional<int> ReadBackupOptions(const std::vector<std::string>& args, BackupOptions& out) {
  namespace po = boost::program_options;
  po::options_description options(
      "scalestudy backup: a consistent copy of a study database (SQLite's online backup; safe "
      "while the server runs), with its server secret");
  options.add_options()("help,h", "show this help")(
      "db", po::value(&out.db_path), "SQLite database")("out", po::value(&out.out_path),
                                                        "the copy (replaced if it exists)")(
      "secret-file", po::value(&out.secret_path),
      "the database's server secret (default: <db>.secret), copied to <out>.secret");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy backup")) return exit_code;
  if (out.db_path.empty() || out.out_path.empty())
    return CommandError("backup", "--db FILE and --out FILE are required", 2);
  if (store::IsPostgresTarget(out.db_path))
    return CommandError(
        "backup",
        "a PostgreSQL database is backed up by PostgreSQL's own tools (pg_dump, or the "
        "server's continuous archiving); to copy one study out of it, use scalestudy copy-db",
        2);
  if (out.secret_path.empty()) out.secret_path = out.db_path + ".secret";
  return std::nullopt;
}

// The copy must be sound before anyone relies on it: an error unless it opens and passes
// PRAGMA integrity_check.
base::Status CheckCopy(const std::string& out_path) {
  auto copy = store::Database::Open(out_path, store::DatabaseOptions{.create = false});
  if (!copy.ok()) return copy.status();
  auto check = (*copy)->Query("PRAGMA integrity_check");
  if (!check.ok()) return base::Status::Error(out_path + ": " + check.status().message());
  auto row = check->Step();
  if (!row.ok() || !*row || check->ColumnText(0) != "ok")
    return base::Status::Error(out_path + ": the copy fails PRAGMA integrity_check");
  return base::Status::Ok();
}

// Without the secret, the copy's participant links cannot be given again: it goes beside the
// copy, readable by its owner only.
int CopySecret(const BackupOptions& o) {
  if (!std::filesystem::exists(o.secret_path)) {
    std::cout << o.out_path << " (integrity ok; no secret file at " << o.secret_path
              << ": keep the server's secret with the copy)\n";
    return 0;
  }
  const std::string out_secret = o.out_path + ".secret";
  std::error_code error;
  std::filesystem::copy_file(o.secret_path, out_secret,
                             std::filesystem::copy_options::overwrite_existing, error);
  if (!error)
    std::filesystem::permissions(
        out_secret, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write,
        std::filesystem::perm_options::replace, error);
  if (error) return CommandError("backup", out_secret + ": " + error.message());
  std::cout << o.out_path << " (integrity ok) and " << out_secret << "\n";
  return 0;
}

int RunBackup(const BackupOptions& o) {
  if (!std::filesystem::is_regular_file(o.db_path))
    return CommandError("backup", o.db_path + ": no such database");
  std::error_code error;
  if (std::filesystem::equivalent(o.db_path, o.out_path, error))
    return CommandError("backup", "--out is the database itself");
  auto db = store::SqliteDatabase::Open(o.db_path, store::DatabaseOptions{.create = false});
  if (!db.ok()) return CommandError("backup", db.status().message());
  // The copy's folder is made when missing (backups/ on a first backup).
  if (const auto folder = std::filesystem::path(o.out_path).parent_path();
      !folder.empty() && !std::filesystem::exists(folder, error)) {
    std::filesystem::create_directories(folder, error);
    if (error)
      return CommandError("backup",
                          "cannot create the folder " + folder.string() + ": " + error.message());
  }
  if (auto s = (*db)->BackupTo(o.out_path); !s.ok()) return CommandError("backup", s.message());
  if (base::Status s = CheckCopy(o.out_path); !s.ok()) return CommandError("backup", s.message());
  return CopySecret(o);
}

}  // namespace

int BackupCommand(const std::vector<std::string>& args) {
  BackupOptions options;
  if (auto exit_code = ReadBackupOptions(args, options)) return *exit_code;
  return RunBackup(options);
}

}  // namespace scalestudy
