// A fixed set of connections to one database (an SQLite file or a PostgreSQL server), lent out
// one per request (a connection is not thread-safe). Acquire blocks while all are lent. SQLite:
// the connections' write transactions queue on one mutex (DatabaseOptions::writers), not on
// SQLite's busy handler. PostgreSQL: a connection found broken (the server restarted) is
// reconnected before it is lent; if that fails it is lent anyway and its calls answer
// kUnavailable (the client's 503), so the pool recovers by itself once the server is back.
#ifndef SERVER_STORE_CONNECTION_POOL_H_
#define SERVER_STORE_CONNECTION_POOL_H_

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "store/database.h"

namespace scalestudy::store {

class ConnectionPool {
 public:
  // A lent connection; returned to the pool when destroyed.
  class Lease {
   public:
    Lease(ConnectionPool& pool, std::unique_ptr<Database> db) : pool_(pool), db_(std::move(db)) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease() { pool_.Return(std::move(db_)); }
    Database& operator*() { return *db_; }
    Database* operator->() { return db_.get(); }

   private:
    ConnectionPool& pool_;
    std::unique_ptr<Database> db_;
  };

  // Opens `size` connections (>= 1) to an existing, migrated database: a file path or a
  // PostgreSQL URI (Database::Open).
  static StatusOr<std::unique_ptr<ConnectionPool>> Open(const std::string& target, int size);
  Lease Acquire();
  Dialect dialect() const { return dialect_; }

 private:
  ConnectionPool() = default;
  void Return(std::unique_ptr<Database> db);

  std::mutex writers_;
  std::mutex mutex_;
  std::condition_variable available_;
  std::vector<std::unique_ptr<Database>> idle_;
  Dialect dialect_ = Dialect::kSqlite;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_CONNECTION_POOL_H_
