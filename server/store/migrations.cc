#include "store/migrations.h"

namespace scalestudy::store {
namespace {

constexpr char kCreateTable[] =
    "CREATE TABLE IF NOT EXISTS schema_migrations ("
    " version INTEGER PRIMARY KEY, name TEXT NOT NULL,"
    " applied_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')))";

}  // namespace

StatusOr<int> SchemaVersion(Database& db) {
  auto exists = db.Prepare(
      "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'schema_migrations'");
  if (!exists.ok()) return exists.status();
  auto row = exists->Step();
  if (!row.ok()) return row.status();
  if (exists->ColumnInt(0) == 0) return 0;
  auto version = db.Prepare("SELECT coalesce(max(version), 0) FROM schema_migrations");
  if (!version.ok()) return version.status();
  if (auto r = version->Step(); !r.ok()) return r.status();
  return static_cast<int>(version->ColumnInt(0));
}

StatusOr<MigrationReport> Migrate(Database& db, const std::vector<Migration>& migrations) {
  for (size_t i = 0; i < migrations.size(); ++i) {
    if (migrations[i].version != static_cast<int>(i) + 1) {
      return Status::Error("migration '" + migrations[i].name + "' has version " +
                           std::to_string(migrations[i].version) + ", expected " +
                           std::to_string(i + 1) +
                           " (migrations are numbered 0001, 0002, ... without gaps)");
    }
  }
  // Foreign keys off while migrating (a table rebuilt by a migration must not cascade deletes
  // into the tables that refer to it; the pragma is a no-op inside a transaction), checked before
  // the commit, and on again whatever happens.
  if (auto s = db.Exec("PRAGMA foreign_keys = OFF"); !s.ok()) return s;
  struct ForeignKeysBackOn {
    Database& db;
    ~ForeignKeysBackOn() { db.Exec("PRAGMA foreign_keys = ON"); }
  } back_on{db};
  auto transaction = Transaction::Begin(db);
  if (!transaction.ok()) return transaction.status();
  if (auto s = db.Exec(kCreateTable); !s.ok()) return s;
  auto current = SchemaVersion(db);
  if (!current.ok()) return current.status();
  const int latest = static_cast<int>(migrations.size());
  if (*current > latest) {
    return Status::Error(db.path() + " is at schema version " + std::to_string(*current) +
                         ", newer than this scalestudy knows (" + std::to_string(latest) +
                         "): use a newer scalestudy");
  }
  for (int v = *current + 1; v <= latest; ++v) {
    const Migration& m = migrations[v - 1];
    if (auto s = db.Exec(m.sql); !s.ok()) {
      return Status::Error("migration " + std::to_string(v) + " (" + m.name +
                           ") failed: " + s.message());
    }
    auto record = db.Prepare("INSERT INTO schema_migrations (version, name) VALUES (?, ?)");
    if (!record.ok()) return record.status();
    if (auto s = record->Bind(1, static_cast<std::int64_t>(v)); !s.ok()) return s;
    if (auto s = record->Bind(2, m.name); !s.ok()) return s;
    if (auto s = record->Run(); !s.ok()) return s;
  }
  auto violations = db.Prepare("PRAGMA foreign_key_check");
  if (!violations.ok()) return violations.status();
  auto violation = violations->Step();
  if (!violation.ok()) return violation.status();
  if (*violation)
    return Status::Error("migrating " + db.path() + " to version " + std::to_string(latest) +
                         " would break a foreign key (table " + violations->ColumnText(0) +
                         "); nothing was changed");
  if (auto s = (*transaction)->Commit(); !s.ok()) return s;
  return MigrationReport{*current, latest};
}

}  // namespace scalestudy::store
