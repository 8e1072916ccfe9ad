// One connection to a study database, SQLite or PostgreSQL, behind one interface: the store's
// SQL (server/store, the only code that speaks SQL) runs on either. Every backend return code is
// checked and becomes a Status whose message names the operation and the backend's own message.
//
// Statements are prepared once per connection and cached by their SQL text: Prepare() of a text
// seen before on this connection reuses it (15-30 us saved a statement; an answer runs 7-8).
// Parameters are written `?` (in order) or `?N` (numbered), whatever the backend; columns are
// 0-based, parameters 1-based. What differs between the dialects (the current time, durations,
// JSON fields) is spelled by SqlDialect (sql_dialect.h).
//
// A connection is not thread-safe: one thread uses it at a time (ConnectionPool lends them).
#ifndef SERVER_STORE_DATABASE_H_
#define SERVER_STORE_DATABASE_H_

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "base/status.h"
#include "store/sql_dialect.h"

namespace scalestudy::store {

using base::Status;
using base::StatusOr;

enum class ColumnType { kNull, kInteger, kReal, kText };

// A backend's prepared statement (SqliteDatabase's, PostgresDatabase's), owned by its connection.
class PreparedStatement {
 public:
  virtual ~PreparedStatement() = default;
  virtual Status Bind(int index, std::int64_t value) = 0;
  virtual Status Bind(int index, double value) = 0;
  virtual Status Bind(int index, std::string_view text) = 0;
  virtual Status BindNull(int index) = 0;
  // true when a row is available, false when the statement is done.
  virtual StatusOr<bool> Step() = 0;
  // Back to before the first Step(), bindings cleared.
  virtual void Reset() = 0;
  virtual ColumnType Type(int column) const = 0;
  virtual std::int64_t ColumnInt(int column) const = 0;
  virtual double ColumnDouble(int column) const = 0;
  virtual std::string ColumnText(int column) const = 0;
  // Rows changed by the statement (INSERT, UPDATE, DELETE), once Step() returned false.
  virtual std::int64_t Changes() const = 0;
  // The statement's SQL as the caller wrote it, for messages.
  virtual const std::string& sql() const = 0;

  bool in_use = false;  // lent out by Database::Prepare (a cached statement is lent once at a time)
};

// A prepared statement lent by Database::Prepare: bind, step through the rows, read columns. It
// goes back to its connection's cache (reset) when destroyed. Move-only; must not outlive its
// connection.
class Statement {
 public:
  Statement(Statement&& other) noexcept : impl_(other.impl_) { other.impl_ = nullptr; }
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  Status Bind(int index, std::int64_t value) { return impl_->Bind(index, value); }
  Status Bind(int index, double value) { return impl_->Bind(index, value); }
  Status Bind(int index, std::string_view text) { return impl_->Bind(index, text); }
  Status BindNull(int index) { return impl_->BindNull(index); }
  Status Bind(int index, int value) { return Bind(index, static_cast<std::int64_t>(value)); }
  Status Bind(int index, bool value) { return Bind(index, std::int64_t{value ? 1 : 0}); }
  Status Bind(int index, const std::string& text) { return Bind(index, std::string_view(text)); }
  Status Bind(int index, const char* text) { return Bind(index, std::string_view(text)); }
  Status Bind(int index, std::nullopt_t) { return BindNull(index); }
  template <typename T>
  Status Bind(int index, const std::optional<T>& value) {
    return value ? Bind(index, *value) : BindNull(index);
  }
  // Binds the arguments to parameters 1, 2, ... in order; stops at the first error.
  template <typename... Args>
  Status BindAll(const Args&... args) {
    Status status;
    int index = 0;
    ((status.ok() ? (status = Bind(++index, args), 0) : 0), ...);
    return status;
  }
  // true when a row is available, false when the statement is done.
  StatusOr<bool> Step() { return impl_->Step(); }
  // Step() that must finish without a row (INSERT, UPDATE, DELETE, DDL).
  Status Run();

  ColumnType Type(int column) const { return impl_->Type(column); }
  std::int64_t ColumnInt(int column) const { return impl_->ColumnInt(column); }
  double ColumnDouble(int column) const { return impl_->ColumnDouble(column); }
  std::string ColumnText(int column) const { return impl_->ColumnText(column); }
  bool ColumnIsNull(int column) const { return Type(column) == ColumnType::kNull; }
  // Rows changed, once the statement is done.
  std::int64_t Changes() const { return impl_->Changes(); }

 private:
  friend class Database;
  explicit Statement(PreparedStatement* impl) : impl_(impl) {}
  void Release();
  PreparedStatement* impl_;  // the connection's, lent
};

// How a database is opened. SQLite's fields are ignored by PostgreSQL and the other way round.
struct DatabaseOptions {
  // SQLite: how long a writer waits for the lock before SQLITE_BUSY.
  int busy_timeout_ms = 5000;
  // SQLite: create the file (0600) if it does not exist. PostgreSQL databases are made by their
  // administrator.
  bool create = true;
  // SQLite: transactions of the connections that share this mutex run one at a time: they queue
  // on it instead of polling SQLite's write lock (whose busy handler sleeps up to 100 ms between
  // tries, so contended writers lose most of their time asleep). Null: SQLite's lock only.
  std::mutex* writers = nullptr;
  // PostgreSQL: seconds to wait for the server when connecting (libpq's connect_timeout).
  int connect_timeout_s = 5;
};

// Whether `target` names a PostgreSQL database (a libpq URI: postgresql://... or postgres://...)
// rather than an SQLite file.
bool IsPostgresTarget(std::string_view target);

class Database {
 public:
  // Opens `target`: a libpq connection URI (IsPostgresTarget) or an SQLite file path. A URI that
  // carries a password is refused: it belongs in PGPASSWORD or ~/.pgpass, not on a command line.
  static StatusOr<std::unique_ptr<Database>> Open(const std::string& target,
                                                  DatabaseOptions options);
  static StatusOr<std::unique_ptr<Database>> Open(const std::string& target) {
    return Open(target, DatabaseOptions{});
  }
  virtual ~Database() = default;

  const SqlDialect& sql() const { return SqlDialect::For(dialect()); }
  virtual Dialect dialect() const = 0;
  // The file path, or the URI, for messages (never a password).
  virtual const std::string& name() const = 0;

  // Runs one or more statements that take no parameters and return no rows.
  virtual Status Exec(std::string_view sql) = 0;
  // The statement for `sql`, from this connection's cache (prepared on first use; a statement
  // used again while it is lent, a nested query, gets a second copy, cached too).
  StatusOr<Statement> Prepare(std::string_view sql);
  // Prepares `sql`, binds `args` and runs it to completion (no rows expected).
  template <typename... Args>
  Status Run(std::string_view sql, const Args&... args) {
    auto statement = Query(sql, args...);
    if (!statement.ok()) return statement.status();
    return statement->Run();
  }
  // Prepares `sql` and binds `args`, ready to Step().
  template <typename... Args>
  StatusOr<Statement> Query(std::string_view sql, const Args&... args) {
    auto statement = Prepare(sql);
    if (!statement.ok()) return statement.status();
    if (Status s = statement->BindAll(args...); !s.ok()) return s;
    return statement;
  }

  // A transaction (Transaction below): SQLite's BEGIN IMMEDIATE (one writer at a time, behind
  // the writers mutex), PostgreSQL's BEGIN (read committed).
  virtual Status Begin() = 0;
  virtual Status Commit() = 0;
  virtual void Rollback() = 0;

  // Whether the connection to the server was lost (PostgreSQL); Reconnect() tries again, and
  // empties the statement cache (prepared statements belong to the lost session).
  virtual bool Broken() const { return false; }
  virtual Status Reconnect() { return Status::Ok(); }

 protected:
  Database() = default;
  virtual StatusOr<std::unique_ptr<PreparedStatement>> PrepareNew(std::string_view sql) = 0;
  // Drops every cached statement (after a reconnect).
  void ForgetStatements() { cache_.clear(); }

 private:
  std::unordered_map<std::string, std::vector<std::unique_ptr<PreparedStatement>>> cache_;
};

// BEGIN ... COMMIT; rolls back when destroyed uncommitted.
class Transaction {
 public:
  static StatusOr<std::unique_ptr<Transaction>> Begin(Database& db);
  ~Transaction();
  Status Commit();

 private:
  explicit Transaction(Database& db) : db_(db) {}
  Database& db_;
  bool done_ = false;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_DATABASE_H_
