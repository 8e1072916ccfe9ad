#include <pwd.h>
#include <unistd.h>

#include <iostream>
#include <optional>

#include "cli/commands.h"
#include "cli/options.h"
#include "store/database.h"
#include "store/migrations.h"
#include "study/accounts.h"

namespace scalestudy {
namespace {

constexpr char kAccountsUsage[] =
    "scalestudy accounts: the experimenters' accounts of a study database\n"
    "  accounts add EMAIL --role superuser|experimenter --db DB   (prints a one-time setup link)\n"
    "  accounts list --db DB\n"
    "  accounts disable EMAIL --db DB | enable EMAIL --db DB\n"
    "  accounts reset EMAIL --db DB                                (a new setup link)\n"
    "  accounts grant EMAIL --study ID --role owner|analyst|viewer --db DB\n"
    "  accounts revoke EMAIL --study ID --db DB\n"
    "add and reset take --public-url URL, the server's address for the printed link.\n";

// Who ran the command, for the audit log: "cli:<user>".
std::string CommandActor() {
  const passwd* user = ::getpwuid(::getuid());
  return std::string("cli:") + (user != nullptr ? user->pw_name : std::to_string(::getuid()));
}

void PrintAccountSetupLink(const study::SetupLink& link, const std::string& public_url) {
  std::cout << "setup link for " << link.email << " (once, until " << link.expires_at << "):\n  "
            << (public_url.empty() ? "http://127.0.0.1:8080" : public_url) << "/admin/setup#"
            << link.token << "\n"
            << "Send it to them privately; it sets their password and logs them in.\n";
}

// What `scalestudy accounts ACTION [EMAIL]` runs, read from its command line.
struct AccountsOptions {
  std::string action;  // add, list, disable, enable, reset, grant, revoke
  std::string email;   // every action but list
  std::string db_path, role, study_id, public_url;
};

std::optional<int> ReadAccountsOptions(const std::vector<std::string>& args, AccountsOptions& out) {
  namespace po = boost::program_options;
  if (args.empty()) return CommandError("accounts", "which action?", 2, kAccountsUsage);
  if (args[0] == "--help" || args[0] == "-h") {
    std::cout << kAccountsUsage;
    return 0;
  }
  const std::string& action = out.action = args[0];
  const bool needs_email = action != "list";
  if (action != "add" && action != "list" && action != "disable" && action != "enable" &&
      action != "reset" && action != "grant" && action != "revoke")
    return CommandError("accounts", "unknown action '" + action + "'", 2, kAccountsUsage);
  if (needs_email && (args.size() < 2 || args[1].rfind("--", 0) == 0))
    return CommandError("accounts", action + " needs an EMAIL", 2, kAccountsUsage);
  if (needs_email) out.email = args[1];
  po::options_description options("options");
  options.add_options()("help,h", "show this help")(
      "db", po::value(&out.db_path), "the study database (SQLite file or PostgreSQL URI)")(
      "role", po::value(&out.role), "add: superuser|experimenter; grant: owner|analyst|viewer")(
      "study", po::value(&out.study_id), "grant, revoke: the study id")(
      "public-url", po::value(&out.public_url),
      "the server's address, for the printed setup link (default http://127.0.0.1:8080)");
  po::variables_map vm;
  const std::vector<std::string> rest(args.begin() + (needs_email ? 2 : 1), args.end());
  if (auto exit_code =
          ParseOptions(rest, options, vm, "scalestudy accounts " + action, kAccountsUsage))
    return exit_code;
  if (out.db_path.empty())
    return CommandError("accounts", "--db DB is required", 2, kAccountsUsage);
  if ((action == "add" || action == "grant") && out.role.empty())
    return CommandError("accounts", action + " needs --role", 2, kAccountsUsage);
  if ((action == "grant" || action == "revoke") && out.study_id.empty())
    return CommandError("accounts", action + " needs --study ID", 2, kAccountsUsage);
  return std::nullopt;
}

int AccountsFailure(const base::Status& status) {
  return CommandError("accounts", status.message(),
                      status.code() == base::StatusCode::kInvalidArgument ? 2 : 1);
}

int ListAccounts(store::Database& db) {
  auto listing = study::ListAccounts(db);
  if (!listing.ok()) return AccountsFailure(listing.status());
  if (listing->empty()) std::cout << "no accounts (the admin token is the only credential)\n";
  for (const study::AccountListing& entry : *listing) {
    const store::AccountRow& a = entry.account;
    std::cout << a.email << "  " << a.role
              << (a.disabled         ? "  disabled"
                  : !a.password_hash ? "  setup link not used yet"
                                     : "")
              << "  since " << a.created_at.substr(0, 10);
    for (const store::MembershipRow& m : entry.memberships)
      std::cout << "\n    " << m.role << " of " << m.study_id;
    std::cout << "\n";
  }
  return 0;
}

int RunAccounts(const AccountsOptions& o) {
  auto db = store::Database::Open(o.db_path);
  if (!db.ok()) return AccountsFailure(db.status());
  if (auto migrated = store::Migrate(**db); !migrated.ok())
    return AccountsFailure(migrated.status());
  const std::string actor = CommandActor();
  const std::string& action = o.action;
  if (action == "add" || action == "reset") {
    auto link = action == "add" ? study::AddAccount(**db, o.email, o.role, actor)
                                : study::ResetAccount(**db, o.email, actor);
    if (!link.ok()) return AccountsFailure(link.status());
    PrintAccountSetupLink(*link, o.public_url);
    return 0;
  }
  if (action == "disable" || action == "enable") {
    if (base::Status s = study::SetAccountDisabled(**db, o.email, action == "disable", actor);
        !s.ok())
      return AccountsFailure(s);
    std::cout << o.email << ": " << action << "d\n";
    return 0;
  }
  if (action == "grant" || action == "revoke") {
    base::Status s = action == "grant"
                         ? study::GrantStudyRole(**db, o.email, o.study_id, o.role, actor)
                         : study::RevokeStudyRole(**db, o.email, o.study_id, actor);
    if (!s.ok()) return AccountsFailure(s);
    std::cout << o.email
              << (action == "grant" ? ": " + o.role + " of " : ": no longer a member of ")
              << o.study_id << "\n";
    return 0;
  }
  return ListAccounts(**db);
}

}  // namespace

int AccountsCommand(const std::vector<std::string>& args) {
  AccountsOptions options;
  if (auto exit_code = ReadAccountsOptions(args, options)) return *exit_code;
  return RunAccounts(options);
}

}  // namespace scalestudy
