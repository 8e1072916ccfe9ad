// The store for replicas: one connection to a PostgreSQL server through libpq, with prepared
// statements (PQprepare once per connection, then PQexecPrepared), text results converted to the
// types the store reads (integers, reals, text; NULL kept apart). The password comes from
// PGPASSWORD or ~/.pgpass, as libpq reads them; a URI that carries one is refused.
//
// A lost connection (the server restarted, the network dropped) makes every call fail with
// kUnavailable until Reconnect() succeeds; ConnectionPool reconnects before lending.
#ifndef SERVER_STORE_POSTGRES_DATABASE_H_
#define SERVER_STORE_POSTGRES_DATABASE_H_

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "store/database.h"

struct pg_conn;

namespace scalestudy::store {

class PostgresDatabase final : public Database {
 public:
  // `uri`: a libpq connection URI (postgresql://user@host:port/database?options).
  static StatusOr<std::unique_ptr<PostgresDatabase>> Open(const std::string& uri,
                                                          const DatabaseOptions& options);
  ~PostgresDatabase() override;

  Dialect dialect() const override { return Dialect::kPostgres; }
  const std::string& name() const override { return uri_; }
  Status Exec(std::string_view sql) override;
  Status Begin() override;
  Status Commit() override;
  void Rollback() override;
  bool Broken() const override;
  Status Reconnect() override;

  // The connection's status as a Status: OK, or kUnavailable naming the server and libpq's
  // message (used by the statements, which share the connection).
  Status ConnectionError(const std::string& what) const;

 protected:
  StatusOr<std::unique_ptr<PreparedStatement>> PrepareNew(std::string_view sql) override;

 private:
  PostgresDatabase(pg_conn* connection, std::string uri)
      : connection_(connection), uri_(std::move(uri)) {}
  Status SetUpSession();

  pg_conn* connection_;
  std::string uri_;
  int statements_ = 0;  // names s1, s2, ... of this session's prepared statements
  std::optional<std::chrono::steady_clock::time_point> last_reconnect_;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_POSTGRES_DATABASE_H_
