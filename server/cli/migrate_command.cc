#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "store/database.h"
#include "store/migrations.h"

namespace scalestudy {

int MigrateCommand(const std::vector<std::string>& args) {
  namespace po = boost::program_options;
  std::string db_path;
  po::options_description options(
      "scalestudy migrate: bring a study database to the current schema");
  options.add_options()("help,h", "show this help")("db", po::value(&db_path),
                                                    "SQLite database file (created if missing) or "
                                                    "PostgreSQL URI (postgresql://...)");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy migrate")) return *exit_code;
  if (db_path.empty()) {
    std::cerr << "scalestudy migrate: --db FILE is required\n";
    return 2;
  }
  auto db = store::Database::Open(db_path);
  if (!db.ok()) {
    std::cerr << "scalestudy migrate: " << db.status().message() << "\n";
    return 1;
  }
  auto report = store::Migrate(**db);
  if (!report.ok()) {
    std::cerr << "scalestudy migrate: " << report.status().message() << "\n";
    return 1;
  }
  std::cout << db_path << ": schema version " << report->to_version;
  if (report->from_version == report->to_version) {
    std::cout << " (up to date)\n";
  } else {
    std::cout << " (applied " << report->to_version - report->from_version
              << " migration(s) from version " << report->from_version << ")\n";
  }
  return 0;
}

}  // namespace scalestudy
