#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "cli/study_choice.h"
#include "store/database.h"
#include "store/migrations.h"
#include "store/study_copy.h"
#include "study/steps/step_type.h"

namespace scalestudy {

int CopyDbCommand(const std::vector<std::string>& args) {
  namespace po = boost::program_options;
  std::string from, to, study_id;
  po::options_description options(
      "scalestudy copy-db: move a study to another database (e.g. from its SQLite file to the "
      "PostgreSQL server of its replicas), checked by comparing the two databases' exports");
  options.add_options()("help,h", "show this help")(
      "from", po::value(&from), "the source: an SQLite file or a PostgreSQL URI (read only)")(
      "to", po::value(&to),
      "the target: an SQLite file (created if missing) or a PostgreSQL URI; migrated first")(
      "study", po::value(&study_id),
      "the study to copy (required when the source holds more than one)");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy copy-db")) return *exit_code;
  auto fail = [](const std::string& message, int code = 1) {
    std::cerr << "scalestudy copy-db: " << message << "\n";
    return code;
  };
  if (from.empty() || to.empty()) return fail("--from and --to are required", 2);
  if (from == to) return fail("--from and --to are the same database", 2);
  auto source = store::Database::Open(from, store::DatabaseOptions{.create = false});
  if (!source.ok()) return fail(source.status().message());
  if (base::Status s = store::CheckSchemaCurrent(**source); !s.ok()) return fail(s.message());
  auto study = ChooseStudy(**source, study_id);
  if (!study.ok())
    return fail(study.status().message(),
                study.status().code() == base::StatusCode::kInvalidArgument ? 2 : 1);
  auto target = store::Database::Open(to);
  if (!target.ok()) return fail(target.status().message());
  if (auto migrated = store::Migrate(**target); !migrated.ok())
    return fail(to + ": " + migrated.status().message());
  auto copied = store::CopyStudy(**source, **target, *study, study::StoredStepKinds());
  if (!copied.ok()) return fail(copied.status().message());
  std::int64_t rows = 0;
  for (const auto& [table, n] : copied->rows) rows += n;
  std::cout << "copied study '" << *study << "' (" << copied->participant_ids.size()
            << " participants, " << rows << " rows) from " << from << " to " << to
            << "; the two exports are equal\n";
  for (const auto& [table, n] : copied->rows)
    if (n > 0) std::cout << "  " << table << ": " << n << "\n";
  std::cout << "Serve it there with the same secret file as before (--secret-file), so that "
               "participants' links keep working.\n";
  return 0;
}

}  // namespace scalestudy
