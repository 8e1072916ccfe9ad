// The embedded backend: one SQLite connection, opened with WAL journaling, synchronous = FULL
// (a committed transaction is on the disk when Commit() returns), foreign keys on and a busy
// timeout. A database it creates is created 0600 (CreatePrivateFile), and SQLite gives its -wal
// and -shm files the database's mode.
#ifndef SERVER_STORE_SQLITE_DATABASE_H_
#define SERVER_STORE_SQLITE_DATABASE_H_

#include <memory>
#include <mutex>
#include <string>

#include "store/database.h"

struct sqlite3;

namespace scalestudy::store {

// Creates an empty file at `path` readable and writable by its owner only (0600), unless a file
// is there already (which is left as it is). What a study stores (Prolific ids, user agents, free
// text) is for the experimenters, not for every user of the machine.
Status CreatePrivateFile(const std::string& path);

class SqliteDatabase final : public Database {
 public:
  // Whether this process may write the database at `path`: its folder (SQLite creates
  // <path>-wal and <path>-shm there) and, where they exist, the file and those two. The error
  // names the one that is not writable and says what to do. (The superuser may write anything
  // but a read-only file system.)
  static Status CheckWritable(const std::string& path);

  static StatusOr<std::unique_ptr<SqliteDatabase>> Open(const std::string& path,
                                                        const DatabaseOptions& options);
  ~SqliteDatabase() override;

  Dialect dialect() const override { return Dialect::kSqlite; }
  const std::string& name() const override { return path_; }
  Status Exec(std::string_view sql) override;
  Status Begin() override;
  Status Commit() override;
  void Rollback() override;

  // A consistent copy of the whole database at `destination` by SQLite's online backup API, safe
  // while other connections write (WAL: one read snapshot, writers are not blocked). Written to
  // `destination`.partial first (created 0600) and renamed, so `destination` is never a half
  // copy; an existing file there is replaced.
  Status BackupTo(const std::string& destination) const;

 protected:
  StatusOr<std::unique_ptr<PreparedStatement>> PrepareNew(std::string_view sql) override;

 private:
  SqliteDatabase(sqlite3* db, std::string path, std::mutex* writers)
      : db_(db), path_(std::move(path)), writers_(writers) {}
  sqlite3* db_;
  std::string path_;
  std::mutex* writers_;
  std::unique_lock<std::mutex> writer_;  // held from Begin() to Commit() or Rollback()
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_SQLITE_DATABASE_H_
