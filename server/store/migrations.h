// Forward-only schema migrations: numbered SQL files, compiled into the binary, applied in one
// transaction, each recorded in schema_migrations. One file per dialect and version:
// migrations/NNNN_name.sql (SQLite) and migrations/postgresql/NNNN_name.sql (PostgreSQL), the
// same numbers and names (checked at build time); a test proves the two schemas equal.
#ifndef SERVER_STORE_MIGRATIONS_H_
#define SERVER_STORE_MIGRATIONS_H_

#include <string>
#include <vector>

#include "store/database.h"

namespace scalestudy::store {

struct Migration {
  int version;       // 1, 2, ... from the file name's number
  std::string name;  // the rest of the file name
  std::string sql;
};

// The files of migrations/ (or migrations/postgresql/) at build time, in version order.
const std::vector<Migration>& BuiltInMigrations(Dialect dialect);

struct MigrationReport {
  int from_version = 0;
  int to_version = 0;
};

// The highest applied version (0 for a new database).
StatusOr<int> SchemaVersion(Database& db);

// OK when the database is at the newest version this binary knows; else an error saying which
// version it has and to run `scalestudy migrate --db <it>` first (for commands that only read).
Status CheckSchemaCurrent(Database& db);

// Applies every migration above the database's version in one transaction: all or nothing.
// Migrations must be numbered 1..n without gaps; a database newer than the newest migration is
// an error (an older scalestudy must not write to it). On PostgreSQL, servers starting together
// migrate one after the other (an advisory lock held by the transaction). Default: the built-in
// migrations of the database's dialect.
StatusOr<MigrationReport> Migrate(Database& db);
StatusOr<MigrationReport> Migrate(Database& db, const std::vector<Migration>& migrations);

}  // namespace scalestudy::store

#endif  // SERVER_STORE_MIGRATIONS_H_
