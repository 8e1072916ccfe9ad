// Fresh study databases for tests, on either backend: an SQLite file in a temporary folder, or a
// new database on the PostgreSQL server whose admin URI is in SCALESTUDY_TEST_POSTGRES
// (scripts/test starts one with scripts/test-postgres and sets it). Without that variable the
// PostgreSQL cases are skipped, unless SCALESTUDY_REQUIRE_POSTGRES is set (as scripts/test
// does), when they fail: CI must never pass by skipping them.
#ifndef TESTS_SERVER_TEST_DATABASES_H_
#define TESTS_SERVER_TEST_DATABASES_H_

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "store/database.h"

namespace scalestudy::testing {

// The PostgreSQL server for tests (an admin URI), or nullopt.
inline std::optional<std::string> TestPostgresUri() {
  const char* uri = std::getenv("SCALESTUDY_TEST_POSTGRES");
  if (uri == nullptr || *uri == '\0') return std::nullopt;
  return std::string(uri);
}

// Skips the current test when there is no PostgreSQL server for tests (fails instead when
// SCALESTUDY_REQUIRE_POSTGRES is set). Use as: if (SkipWithoutPostgres()) GTEST_SKIP();
inline bool SkipWithoutPostgres() {
  if (TestPostgresUri()) return false;
  if (std::getenv("SCALESTUDY_REQUIRE_POSTGRES") != nullptr)
    ADD_FAILURE() << "SCALESTUDY_REQUIRE_POSTGRES is set but SCALESTUDY_TEST_POSTGRES is not";
  return true;
}

// `uri` (postgresql://user@host:port/db?options) naming the database `name` instead.
inline std::string WithDatabaseName(const std::string& uri, const std::string& name) {
  const size_t authority = uri.find("://") + 3;
  const size_t path = uri.find('/', authority);
  const size_t query = uri.find('?', authority);
  const std::string options = query == std::string::npos ? "" : uri.substr(query);
  return uri.substr(0, path == std::string::npos ? query : path) + "/" + name + options;
}

enum class Backend { kSqlite, kPostgres };

inline std::string BackendName(Backend backend) {
  return backend == Backend::kSqlite ? "sqlite" : "postgresql";
}

// A database of its own for one test: `target()` is what Database::Open and the engine take.
// Removed (the file, or the PostgreSQL database) when destroyed.
class TestDatabase {
 public:
  TestDatabase(Backend backend, const std::string& name) : backend_(backend) {
    static std::atomic<int> counter{0};
    const std::string unique =
        name + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
    if (backend == Backend::kSqlite) {
      dir_ = (std::filesystem::temp_directory_path() / ("scalestudy_db_" + unique)).string();
      std::filesystem::remove_all(dir_);
      std::filesystem::create_directories(dir_);
      target_ = dir_ + "/study.sqlite3";
      return;
    }
    const std::optional<std::string> admin = TestPostgresUri();
    if (!admin) throw std::runtime_error("no SCALESTUDY_TEST_POSTGRES");
    admin_ = *admin;
    name_ = "scalestudy_" + unique;
    for (char& c : name_) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    auto db = store::Database::Open(admin_).value();
    if (!db->Exec("CREATE DATABASE " + name_).ok())
      throw std::runtime_error("cannot create database " + name_);
    target_ = WithDatabaseName(admin_, name_);
  }
  ~TestDatabase() {
    if (backend_ == Backend::kSqlite) {
      std::filesystem::remove_all(dir_);
      return;
    }
    if (auto db = store::Database::Open(admin_); db.ok())
      (*db)->Exec("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)").IgnoreError();  // cleanup
  }
  TestDatabase(const TestDatabase&) = delete;
  TestDatabase& operator=(const TestDatabase&) = delete;

  Backend backend() const { return backend_; }
  const std::string& target() const { return target_; }
  // A folder for the test's other files (SQLite: the database's own folder).
  std::string folder() const {
    return dir_.empty() ? std::filesystem::temp_directory_path().string() : dir_;
  }

 private:
  Backend backend_;
  std::string dir_, admin_, name_, target_;
};

}  // namespace scalestudy::testing

#endif  // TESTS_SERVER_TEST_DATABASES_H_
