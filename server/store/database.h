// A thin RAII layer over SQLite: every sqlite3 return code is checked and becomes a Status whose
// message names the operation and SQLite's own message. The only code that speaks SQL is in
// server/store.
#ifndef SERVER_STORE_DATABASE_H_
#define SERVER_STORE_DATABASE_H_

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include "base/status.h"

struct sqlite3;
struct sqlite3_stmt;

namespace scalestudy::store {

using base::Status;
using base::StatusOr;

// A prepared statement; move-only. Parameters are 1-based, columns 0-based.
class Statement {
 public:
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  Status Bind(int index, std::int64_t value);
  Status Bind(int index, double value);
  Status Bind(int index, std::string_view text);
  Status BindNull(int index);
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
  StatusOr<bool> Step();
  // Step() that must finish without a row (INSERT, UPDATE, DELETE, DDL).
  Status Run();
  // Back to before the first Step(), bindings kept.
  Status Reset();

  enum class ColumnType { kNull, kInteger, kReal, kText, kBlob };
  ColumnType Type(int column) const;
  std::int64_t ColumnInt(int column) const;
  double ColumnDouble(int column) const;
  std::string ColumnText(int column) const;
  bool ColumnIsNull(int column) const;

 private:
  friend class Database;
  Statement(sqlite3* db, sqlite3_stmt* statement) : db_(db), statement_(statement) {}
  Status Check(int code, const char* what) const;
  sqlite3* db_;
  sqlite3_stmt* statement_;
};

// Creates an empty file at `path` readable and writable by its owner only (0600), unless a file
// is there already (which is left as it is). What a study stores (Prolific ids, user agents, free
// text) is for the experimenters, not for every user of the machine.
Status CreatePrivateFile(const std::string& path);

// One connection. Opened with WAL journaling, synchronous = FULL (a committed transaction is on
// the disk when Commit() returns), foreign keys on and a busy timeout. A database it creates is
// created 0600 (CreatePrivateFile), and SQLite gives its -wal and -shm files the database's
// mode. Not thread-safe: use one connection per thread.
class Database {
 public:
  struct Options {
    int busy_timeout_ms = 5000;  // how long a writer waits for the lock before SQLITE_BUSY
    bool create = true;          // create the file if it does not exist
    // Transactions of the connections that share this mutex run one at a time: they queue on it
    // instead of polling SQLite's write lock (whose busy handler sleeps up to 100 ms between
    // tries, so contended writers lose most of their time asleep). Null: SQLite's lock only.
    std::mutex* writers = nullptr;
  };

  // Whether this process may write the database at `path`: its folder (SQLite creates
  // <path>-wal and <path>-shm there) and, where they exist, the file and those two. The error
  // names the one that is not writable and says what to do. (The superuser may write anything
  // but a read-only file system.)
  static Status CheckWritable(const std::string& path);

  static StatusOr<std::unique_ptr<Database>> Open(const std::string& path, Options options);
  static StatusOr<std::unique_ptr<Database>> Open(const std::string& path) {
    return Open(path, Options{});
  }
  ~Database();

  // Runs one or more statements that return no rows.
  Status Exec(std::string_view sql);
  StatusOr<Statement> Prepare(std::string_view sql);
  // Prepares `sql`, binds `args` and runs it to completion (no rows expected).
  template <typename... Args>
  Status Run(std::string_view sql, const Args&... args) {
    auto statement = Prepare(sql);
    if (!statement.ok()) return statement.status();
    if (Status s = statement->BindAll(args...); !s.ok()) return s;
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
  // A consistent copy of the whole database at `destination` by SQLite's online backup API, safe
  // while other connections write (WAL: one read snapshot, writers are not blocked). Written to
  // `destination`.partial first (created 0600) and renamed, so `destination` is never a half
  // copy; an existing file there is replaced.
  Status BackupTo(const std::string& destination) const;

  // Rows changed by the last INSERT, UPDATE or DELETE.
  int Changes() const;
  std::int64_t LastInsertRowId() const;
  const std::string& path() const { return path_; }
  std::mutex* writers() const { return writers_; }

 private:
  Database(sqlite3* db, std::string path, std::mutex* writers)
      : db_(db), path_(std::move(path)), writers_(writers) {}
  sqlite3* db_;
  std::string path_;
  std::mutex* writers_;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back when destroyed uncommitted. Holds the connection's
// `writers` mutex (Database::Options), if any, from before BEGIN until COMMIT or ROLLBACK.
class Transaction {
 public:
  static StatusOr<std::unique_ptr<Transaction>> Begin(Database& db);
  ~Transaction();
  Status Commit();

 private:
  Transaction(Database& db, std::unique_lock<std::mutex> writer)
      : db_(db), writer_(std::move(writer)) {}
  Database& db_;
  bool done_ = false;
  std::unique_lock<std::mutex> writer_;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_DATABASE_H_
