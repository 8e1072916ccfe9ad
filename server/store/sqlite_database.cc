#include "store/sqlite_database.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace scalestudy::store {
namespace {

Status Error(sqlite3* db, int code, std::string_view what) {
  std::string message = std::string(what) + ": " + sqlite3_errstr(code);
  if (db != nullptr && sqlite3_errcode(db) == code)
    message += " (" + std::string(sqlite3_errmsg(db)) + ")";
  return Status::Error(message);
}

class SqliteStatement final : public PreparedStatement {
 public:
  SqliteStatement(sqlite3* db, sqlite3_stmt* statement, std::string sql)
      : db_(db), statement_(statement), sql_(std::move(sql)) {}
  ~SqliteStatement() override { sqlite3_finalize(statement_); }

  Status Bind(int index, std::int64_t value) override {
    return Check(sqlite3_bind_int64(statement_, index, value), "bind");
  }
  Status Bind(int index, double value) override {
    return Check(sqlite3_bind_double(statement_, index, value), "bind");
  }
  Status Bind(int index, std::string_view text) override {
    return Check(sqlite3_bind_text(statement_, index, text.data(), static_cast<int>(text.size()),
                                   SQLITE_TRANSIENT),
                 "bind");
  }
  Status BindNull(int index) override {
    return Check(sqlite3_bind_null(statement_, index), "bind");
  }
  StatusOr<bool> Step() override {
    const int code = sqlite3_step(statement_);
    if (code == SQLITE_ROW) return true;
    if (code == SQLITE_DONE) {
      changes_ = sqlite3_changes(db_);
      return false;
    }
    return Check(code, "step");
  }
  void Reset() override {
    sqlite3_reset(statement_);
    sqlite3_clear_bindings(statement_);
    changes_ = 0;
  }
  ColumnType Type(int column) const override {
    switch (sqlite3_column_type(statement_, column)) {
      case SQLITE_INTEGER:
        return ColumnType::kInteger;
      case SQLITE_FLOAT:
        return ColumnType::kReal;
      case SQLITE_NULL:
        return ColumnType::kNull;
      default:
        return ColumnType::kText;
    }
  }
  std::int64_t ColumnInt(int column) const override {
    return sqlite3_column_int64(statement_, column);
  }
  double ColumnDouble(int column) const override {
    return sqlite3_column_double(statement_, column);
  }
  std::string ColumnText(int column) const override {
    const auto* text = sqlite3_column_text(statement_, column);
    return text == nullptr ? std::string()
                           : std::string(reinterpret_cast<const char*>(text),
                                         sqlite3_column_bytes(statement_, column));
  }
  std::int64_t Changes() const override { return changes_; }
  const std::string& sql() const override { return sql_; }

 private:
  Status Check(int code, const char* what) const {
    if (code == SQLITE_OK) return Status::Ok();
    return Error(db_, code, std::string(what) + " in '" + sql_ + "'");
  }
  sqlite3* db_;
  sqlite3_stmt* statement_;
  std::string sql_;
  std::int64_t changes_ = 0;
};

}  // namespace

Status CreatePrivateFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd >= 0) {
    // The umask may only take bits away, but say it explicitly.
    const int changed = ::fchmod(fd, 0600);
    ::close(fd);
    if (changed != 0) return Status::Error("chmod 0600 " + path + ": " + std::strerror(errno));
    return Status::Ok();
  }
  if (errno == EEXIST) return Status::Ok();
  if (errno == ENOENT) {
    std::string folder = std::filesystem::path(path).parent_path().string();
    return Status::Error("cannot create " + path + ": the folder " +
                         (folder.empty() ? std::string(".") : folder) + " does not exist");
  }
  return Status::Error("cannot create " + path + ": " + std::strerror(errno));
}

Status SqliteDatabase::CheckWritable(const std::string& path) {
  std::string folder = std::filesystem::path(path).parent_path().string();
  if (folder.empty()) folder = ".";
  const std::string user = "this user (uid " + std::to_string(::geteuid()) + ")";
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    return Status::Error("the folder " + folder + " is not writable by " + user + " (" +
                         std::strerror(errno) + "): SQLite creates " + path + "-wal and " + path +
                         "-shm beside the database; give this user write access to the folder, "
                         "or choose a --db in a writable folder");
  }
  for (const std::string& file : {path, path + "-wal", path + "-shm"}) {
    if (::access(file.c_str(), F_OK) == 0 && ::access(file.c_str(), W_OK) != 0) {
      return Status::Error(file + " is not writable by " + user + " (" + std::strerror(errno) +
                           "): every answer is written there; fix its owner or mode (chown, "
                           "chmod u+w), or run the server as the user who owns it");
    }
  }
  return Status::Ok();
}

StatusOr<std::unique_ptr<SqliteDatabase>> SqliteDatabase::Open(const std::string& path,
                                                               const DatabaseOptions& options) {
  if (options.create && path != ":memory:" && !path.empty()) {
    if (Status s = CreatePrivateFile(path); !s.ok()) return s;
  }
  sqlite3* db = nullptr;
  const int flags =
      SQLITE_OPEN_READWRITE | (options.create ? SQLITE_OPEN_CREATE : 0) | SQLITE_OPEN_NOMUTEX;
  const int code = sqlite3_open_v2(path.c_str(), &db, flags, nullptr);
  if (code != SQLITE_OK) {
    Status error = Error(db, code, "open " + path);
    sqlite3_close(db);
    return error;
  }
  std::unique_ptr<SqliteDatabase> database(new SqliteDatabase(db, path, options.writers));
  if (int c = sqlite3_busy_timeout(db, options.busy_timeout_ms); c != SQLITE_OK) {
    return Error(db, c, "busy timeout on " + path);
  }
  // WAL: readers do not block the writer. synchronous = FULL: every commit syncs the WAL to the
  // disk before COMMIT returns, so a transaction the server acknowledged survives a power cut or
  // a kernel crash, not only a crash of the process (NORMAL would leave the last commits in the
  // page cache).
  if (auto s = database->Exec("PRAGMA journal_mode = WAL; PRAGMA synchronous = FULL; "
                              "PRAGMA foreign_keys = ON;");
      !s.ok()) {
    return Status::Error(path + ": " + s.message());
  }
  return database;
}

SqliteDatabase::~SqliteDatabase() {
  ForgetStatements();  // finalized before the connection closes
  sqlite3_close_v2(db_);
}

Status SqliteDatabase::Exec(std::string_view sql) {
  char* message = nullptr;
  const std::string text(sql);
  const int code = sqlite3_exec(db_, text.c_str(), nullptr, nullptr, &message);
  if (code == SQLITE_OK) return Status::Ok();
  std::string error =
      std::string(sqlite3_errstr(code)) + (message ? std::string(": ") + message : "");
  sqlite3_free(message);
  return Status::Error("exec: " + error);
}

StatusOr<std::unique_ptr<PreparedStatement>> SqliteDatabase::PrepareNew(std::string_view sql) {
  sqlite3_stmt* statement = nullptr;
  const int code = sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()),
                                      SQLITE_PREPARE_PERSISTENT, &statement, nullptr);
  if (code != SQLITE_OK) {
    sqlite3_finalize(statement);
    return Error(db_, code, "prepare '" + std::string(sql) + "'");
  }
  return std::unique_ptr<PreparedStatement>(
      std::make_unique<SqliteStatement>(db_, statement, std::string(sql)));
}

Status SqliteDatabase::Begin() {
  std::unique_lock<std::mutex> writer;
  if (writers_ != nullptr) writer = std::unique_lock(*writers_);
  if (auto s = Exec("BEGIN IMMEDIATE"); !s.ok()) return s;
  writer_ = std::move(writer);
  return Status::Ok();
}

Status SqliteDatabase::Commit() {
  Status status = Exec("COMMIT");
  if (!status.ok()) Exec("ROLLBACK").IgnoreError();  // the commit's error is the one to report
  if (writer_.owns_lock()) writer_.unlock();
  return status;
}

void SqliteDatabase::Rollback() {
  Exec("ROLLBACK").IgnoreError();  // nothing to roll back, or a broken connection: nothing to do
  if (writer_.owns_lock()) writer_.unlock();
}

Status SqliteDatabase::BackupTo(const std::string& destination) const {
  const std::string partial = destination + ".partial";
  std::remove(partial.c_str());
  if (Status s = CreatePrivateFile(partial); !s.ok()) return s;
  sqlite3* copy = nullptr;
  int code =
      sqlite3_open_v2(partial.c_str(), &copy, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  if (code != SQLITE_OK) {
    Status error = Error(copy, code, "open " + partial);
    sqlite3_close_v2(copy);
    return error;
  }
  sqlite3_backup* backup = sqlite3_backup_init(copy, "main", db_, "main");
  if (backup == nullptr) {
    Status error = Error(copy, sqlite3_errcode(copy), "backup of " + path_);
    sqlite3_close_v2(copy);
    std::remove(partial.c_str());
    return error;
  }
  code = sqlite3_backup_step(backup, -1);  // every page in one read snapshot
  sqlite3_backup_finish(backup);
  if (code != SQLITE_DONE) {
    Status error = Error(copy, code, "backup of " + path_);
    sqlite3_close_v2(copy);
    std::remove(partial.c_str());
    return error;
  }
  code = sqlite3_close(copy);
  if (code != SQLITE_OK) return Error(nullptr, code, "close " + partial);
  if (std::rename(partial.c_str(), destination.c_str()) != 0)
    return Status::Error("rename " + partial + " to " + destination + ": " + std::strerror(errno));
  return Status::Ok();
}

}  // namespace scalestudy::store
