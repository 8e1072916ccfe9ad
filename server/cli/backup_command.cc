#include <filesystem>
#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "store/sqlite_database.h"

namespace scalestudy {

int BackupCommand(const std::vector<std::string>& args) {
  namespace po = boost::program_options;
  std::string db_path, out_path, secret_path;
  po::options_description options(
      "scalestudy backup: a consistent copy of a study database (SQLite's online backup; safe "
      "while the server runs), with its server secret");
  options.add_options()("help,h", "show this help")("db", po::value(&db_path), "SQLite database")(
      "out", po::value(&out_path), "the copy (replaced if it exists)")(
      "secret-file", po::value(&secret_path),
      "the database's server secret (default: <db>.secret), copied to <out>.secret");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy backup")) return *exit_code;
  auto fail = [](const std::string& message, int code = 1) {
    std::cerr << "scalestudy backup: " << message << "\n";
    return code;
  };
  if (db_path.empty() || out_path.empty()) return fail("--db FILE and --out FILE are required", 2);
  if (store::IsPostgresTarget(db_path))
    return fail(
        "a PostgreSQL database is backed up by PostgreSQL's own tools (pg_dump, or the "
        "server's continuous archiving); to copy one study out of it, use scalestudy copy-db",
        2);
  if (!std::filesystem::is_regular_file(db_path)) return fail(db_path + ": no such database");
  std::error_code error;
  if (std::filesystem::equivalent(db_path, out_path, error))
    return fail("--out is the database itself");
  auto db = store::SqliteDatabase::Open(db_path, store::DatabaseOptions{.create = false});
  if (!db.ok()) return fail(db.status().message());
  // The copy's folder is made when missing (backups/ on a first backup).
  if (const auto folder = std::filesystem::path(out_path).parent_path();
      !folder.empty() && !std::filesystem::exists(folder, error)) {
    std::filesystem::create_directories(folder, error);
    if (error) return fail("cannot create the folder " + folder.string() + ": " + error.message());
  }
  if (auto s = (*db)->BackupTo(out_path); !s.ok()) return fail(s.message());

  // The copy must be sound before anyone relies on it.
  auto copy = store::Database::Open(out_path, store::DatabaseOptions{.create = false});
  if (!copy.ok()) return fail(copy.status().message());
  auto check = (*copy)->Query("PRAGMA integrity_check");
  if (!check.ok()) return fail(out_path + ": " + check.status().message());
  auto row = check->Step();
  if (!row.ok() || !*row || check->ColumnText(0) != "ok")
    return fail(out_path + ": the copy fails PRAGMA integrity_check");

  // Without the secret, the copy's participant links cannot be given again.
  if (secret_path.empty()) secret_path = db_path + ".secret";
  if (std::filesystem::exists(secret_path)) {
    const std::string out_secret = out_path + ".secret";
    std::filesystem::copy_file(secret_path, out_secret,
                               std::filesystem::copy_options::overwrite_existing, error);
    if (!error)
      std::filesystem::permissions(
          out_secret, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write,
          std::filesystem::perm_options::replace, error);
    if (error) return fail(out_secret + ": " + error.message());
    std::cout << out_path << " (integrity ok) and " << out_secret << "\n";
  } else {
    std::cout << out_path << " (integrity ok; no secret file at " << secret_path
              << ": keep the server's secret with the copy)\n";
  }
  return 0;
}

}  // namespace scalestudy
