#include "store/migrations.h"

namespace scalestudy::store {
namespace {

constexpr char kCreateTableSqlite[] =
    "CREATE TABLE IF NOT EXISTS schema_migrations ("
    " version INTEGER PRIMARY KEY, name TEXT NOT NULL,"
    " applied_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')))";
// Before migration 1 defines scalestudy_now(): its expression, inline.
constexpr char kCreateTablePostgres[] =
    "CREATE TABLE IF NOT EXISTS schema_migrations ("
    " version BIGINT PRIMARY KEY, name TEXT NOT NULL,"
    " applied_at TEXT NOT NULL DEFAULT to_char(clock_timestamp() AT TIME ZONE 'UTC', "
    "'YYYY-MM-DD\"T\"HH24:MI:SS.MS\"Z\"'))";
// Any number: the key of the advisory lock that migrating servers take in turn.
constexpr char kMigrationLock[] = "SELECT pg_advisory_xact_lock(5357521706)";

// SQLite only: foreign keys are off while migrating (a table rebuilt by a migration must not
// cascade deletes into the tables that refer to it; the pragma is a no-op inside a transaction)
// and on again afterwards, whatever happens.
class ForeignKeysOff {
 public:
  explicit ForeignKeysOff(Database& db) : db_(db) {
    if (db_.dialect() == Dialect::kSqlite) status_ = db_.Exec("PRAGMA foreign_keys = OFF");
  }
  ~ForeignKeysOff() {
    // Fails only on a broken connection, which the pool reconnects (with foreign keys on).
    if (db_.dialect() == Dialect::kSqlite) db_.Exec("PRAGMA foreign_keys = ON").IgnoreError();
  }
  const Status& status() const { return status_; }

 private:
  Database& db_;
  Status status_;
};

// SQLite only (PostgreSQL checks every foreign key as it goes): whether the migrated data still
// satisfy every foreign key.
Status CheckForeignKeys(Database& db, int latest) {
  if (db.dialect() != Dialect::kSqlite) return Status::Ok();
  auto violations = db.Prepare("PRAGMA foreign_key_check");
  if (!violations.ok()) return violations.status();
  auto violation = violations->Step();
  if (!violation.ok()) return violation.status();
  if (*violation)
    return Status::Error("migrating " + db.name() + " to version " + std::to_string(latest) +
                         " would break a foreign key (table " + violations->ColumnText(0) +
                         "); nothing was changed");
  return Status::Ok();
}

}  // namespace

StatusOr<int> SchemaVersion(Database& db) {
  auto exists = db.Prepare(db.dialect() == Dialect::kSqlite
                               ? "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND "
                                 "name = 'schema_migrations'"
                               : "SELECT count(*) FROM pg_catalog.pg_tables WHERE tablename = "
                                 "'schema_migrations' AND schemaname = current_schema()");
  if (!exists.ok()) return exists.status();
  auto row = exists->Step();
  if (!row.ok()) return row.status();
  if (exists->ColumnInt(0) == 0) return 0;
  auto version = db.Prepare("SELECT coalesce(max(version), 0) FROM schema_migrations");
  if (!version.ok()) return version.status();
  if (auto r = version->Step(); !r.ok()) return r.status();
  return static_cast<int>(version->ColumnInt(0));
}

Status CheckSchemaCurrent(Database& db) {
  auto version = SchemaVersion(db);
  if (!version.ok()) return Status::Error(db.name() + ": " + version.status().message());
  const int latest = static_cast<int>(BuiltInMigrations(db.dialect()).size());
  if (*version == latest) return Status::Ok();
  return Status::Error(db.name() + " has schema version " + std::to_string(*version) +
                       ", this scalestudy " + std::to_string(latest) +
                       ": run scalestudy migrate --db " + db.name() + " (or serve it once) first");
}

StatusOr<MigrationReport> Migrate(Database& db) {
  return Migrate(db, BuiltInMigrations(db.dialect()));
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
  const ForeignKeysOff foreign_keys_off(db);
  if (!foreign_keys_off.status().ok()) return foreign_keys_off.status();
  auto transaction = Transaction::Begin(db);
  if (!transaction.ok()) return transaction.status();
  const bool sqlite = db.dialect() == Dialect::kSqlite;
  if (!sqlite) {
    if (auto s = db.Exec(kMigrationLock); !s.ok()) return s;
  }
  if (auto s = db.Exec(sqlite ? kCreateTableSqlite : kCreateTablePostgres); !s.ok()) return s;
  auto current = SchemaVersion(db);
  if (!current.ok()) return current.status();
  const int latest = static_cast<int>(migrations.size());
  if (*current > latest) {
    return Status::Error(db.name() + " is at schema version " + std::to_string(*current) +
                         ", newer than this scalestudy knows (" + std::to_string(latest) +
                         "): use a newer scalestudy");
  }
  for (int v = *current + 1; v <= latest; ++v) {
    const Migration& m = migrations[v - 1];
    if (auto s = db.Exec(m.sql); !s.ok()) {
      return Status::Error("migration " + std::to_string(v) + " (" + m.name +
                           ") failed: " + s.message());
    }
    if (auto s = db.Run("INSERT INTO schema_migrations (version, name) VALUES (?, ?)",
                        static_cast<std::int64_t>(v), m.name);
        !s.ok())
      return s;
  }
  if (Status s = CheckForeignKeys(db, latest); !s.ok()) return s;
  if (auto s = (*transaction)->Commit(); !s.ok()) return s;
  return MigrationReport{*current, latest};
}

}  // namespace scalestudy::store
