#include "store/postgres_database.h"

#include <libpq-fe.h>

#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <vector>

namespace scalestudy::store {
namespace {

// Type OIDs of the results the store reads (pg_type.h).
constexpr Oid kBool = 16, kInt8 = 20, kInt2 = 21, kInt4 = 23, kOid = 26, kFloat4 = 700,
              kFloat8 = 701, kNumeric = 1700;

// The whole number `text` spells within int64 ("12", "-3"); nullopt for "1.5", "NaN", or one
// out of range.
std::optional<std::int64_t> WholeNumber(const char* text) {
  std::int64_t value = 0;
  const char* end = text + std::strlen(text);
  const auto [stop, error] = std::from_chars(text, end, value);
  if (error != std::errc() || stop != end) return std::nullopt;
  return value;
}

std::string ResultError(const PGresult* result) {
  std::string message = result ? PQresultErrorMessage(result) : "no result";
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  if (result != nullptr) {
    if (const char* state = PQresultErrorField(result, PG_DIAG_SQLSTATE); state != nullptr)
      message += " (SQLSTATE " + std::string(state) + ")";
  }
  return message;
}

struct ResultDeleter {
  void operator()(PGresult* result) const { PQclear(result); }
};
using Result = std::unique_ptr<PGresult, ResultDeleter>;

class PostgresStatement final : public PreparedStatement {
 public:
  PostgresStatement(PostgresDatabase& db, pg_conn* connection, std::string name, std::string sql,
                    int parameters)
      : db_(db),
        connection_(connection),
        name_(std::move(name)),
        sql_(std::move(sql)),
        parameters_(static_cast<size_t>(parameters)) {}

  Status Bind(int index, std::int64_t value) override { return Set(index, std::to_string(value)); }
  Status Bind(int index, double value) override {
    // The shortest text that reads back as the same double: PostgreSQL's float8 input and
    // output are exact for it.
    char text[32];
    const auto [end, error] = std::to_chars(text, text + sizeof(text), value);
    if (error != std::errc()) return Status::Error("bind: cannot write a double");
    return Set(index, std::string(text, end));
  }
  Status Bind(int index, std::string_view text) override { return Set(index, std::string(text)); }
  Status BindNull(int index) override {
    if (Status s = CheckIndex(index); !s.ok()) return s;
    parameters_[static_cast<size_t>(index - 1)].reset();
    return Status::Ok();
  }

  StatusOr<bool> Step() override {
    if (!result_) {
      if (Status s = db_.ConnectionError("step"); !s.ok()) return s;
      std::vector<const char*> values;
      for (const auto& p : parameters_) values.push_back(p ? p->c_str() : nullptr);
      result_.reset(PQexecPrepared(connection_, name_.c_str(), static_cast<int>(values.size()),
                                   values.data(), nullptr, nullptr, 0));
      const ExecStatusType status = result_ ? PQresultStatus(result_.get()) : PGRES_FATAL_ERROR;
      if (status != PGRES_TUPLES_OK && status != PGRES_COMMAND_OK) {
        Status connection = db_.ConnectionError("step in '" + sql_ + "'");
        Status error = connection.ok()
                           ? Status::Error("step in '" + sql_ + "': " + ResultError(result_.get()))
                           : connection;
        result_.reset();
        return error;
      }
      const char* tuples = PQcmdTuples(result_.get());
      changes_ = (tuples && *tuples) ? std::atoll(tuples) : 0;
      row_ = -1;
    }
    ++row_;
    return row_ < PQntuples(result_.get());
  }

  void Reset() override {
    result_.reset();
    for (auto& p : parameters_) p.reset();
    row_ = -1;
    changes_ = 0;
  }

  ColumnType Type(int column) const override {
    if (PQgetisnull(result_.get(), row_, column)) return ColumnType::kNull;
    switch (PQftype(result_.get(), column)) {
      case kBool:
      case kInt8:
      case kInt2:
      case kInt4:
      case kOid:
        return ColumnType::kInteger;
      case kFloat4:
      case kFloat8:
        return ColumnType::kReal;
      case kNumeric:  // SUM() of integers, CAST AS numeric: typed as SQLite would type it
        return WholeNumber(Value(column)) ? ColumnType::kInteger : ColumnType::kReal;
      default:
        return ColumnType::kText;
    }
  }
  std::int64_t ColumnInt(int column) const override {
    const char* text = Value(column);
    if (PQftype(result_.get(), column) == kBool) return text[0] == 't' ? 1 : 0;
    if (const auto whole = WholeNumber(text)) return *whole;
    return static_cast<std::int64_t>(std::strtod(text, nullptr));  // as SQLite: truncated
  }
  double ColumnDouble(int column) const override {
    const char* text = Value(column);
    if (PQftype(result_.get(), column) == kBool) return text[0] == 't' ? 1 : 0;
    return std::strtod(text, nullptr);
  }
  std::string ColumnText(int column) const override {
    return std::string(Value(column),
                       static_cast<size_t>(PQgetlength(result_.get(), row_, column)));
  }
  std::int64_t Changes() const override { return changes_; }
  const std::string& sql() const override { return sql_; }

 private:
  Status CheckIndex(int index) const {
    if (index < 1 || index > static_cast<int>(parameters_.size()))
      return Status::Error("bind: parameter " + std::to_string(index) + " of " +
                           std::to_string(parameters_.size()) + " in '" + sql_ + "'");
    return Status::Ok();
  }
  Status Set(int index, std::string value) {
    if (Status s = CheckIndex(index); !s.ok()) return s;
    parameters_[static_cast<size_t>(index - 1)] = std::move(value);
    return Status::Ok();
  }
  // The current row's text of `column` ("" for NULL).
  const char* Value(int column) const { return PQgetvalue(result_.get(), row_, column); }

  PostgresDatabase& db_;
  pg_conn* connection_;
  std::string name_, sql_;
  std::vector<std::optional<std::string>> parameters_;
  Result result_;
  int row_ = -1;
  std::int64_t changes_ = 0;
};

void IgnoreNotice(void*, const char*) {}

}  // namespace

StatusOr<std::unique_ptr<PostgresDatabase>> PostgresDatabase::Open(const std::string& uri,
                                                                   const DatabaseOptions& options) {
  char* parse_error = nullptr;
  PQconninfoOption* parsed = PQconninfoParse(uri.c_str(), &parse_error);
  if (parsed == nullptr) {
    std::string message = parse_error ? parse_error : "out of memory";
    PQfreemem(parse_error);
    while (!message.empty() && message.back() == '\n') message.pop_back();
    return Status::InvalidArgument("db", "not a PostgreSQL connection URI: " + message);
  }
  bool has_password = false, has_timeout = false;
  for (PQconninfoOption* o = parsed; o->keyword != nullptr; ++o) {
    if (o->val == nullptr || *o->val == '\0') continue;
    has_password |= std::strcmp(o->keyword, "password") == 0;
    has_timeout |= std::strcmp(o->keyword, "connect_timeout") == 0;
  }
  PQconninfoFree(parsed);
  if (has_password)
    return Status::InvalidArgument(
        "db",
        "the PostgreSQL URI carries a password, which a command line shows to every user of "
        "the machine: remove it and set PGPASSWORD or write it to ~/.pgpass");
  const std::string timeout = std::to_string(options.connect_timeout_s);
  const char* keywords[] = {"dbname", has_timeout ? nullptr : "connect_timeout", nullptr};
  const char* values[] = {uri.c_str(), timeout.c_str(), nullptr};
  pg_conn* connection = PQconnectdbParams(keywords, values, /*expand_dbname=*/1);
  if (connection == nullptr) return Status::Unavailable("cannot allocate a PostgreSQL connection");
  std::unique_ptr<PostgresDatabase> db(new PostgresDatabase(connection, uri));
  if (Status s = db->ConnectionError("connect"); !s.ok()) return s;
  PQsetNoticeProcessor(connection, IgnoreNotice, nullptr);
  if (Status s = db->SetUpSession(); !s.ok()) return s;
  return db;
}

PostgresDatabase::~PostgresDatabase() {
  ForgetStatements();
  PQfinish(connection_);
}

Status PostgresDatabase::SetUpSession() {
  // Times are written and compared in UTC; the store's text is the same whatever the server's
  // zone.
  return Exec("SET TIME ZONE 'UTC'");
}

Status PostgresDatabase::ConnectionError(const std::string& what) const {
  if (PQstatus(connection_) == CONNECTION_OK) return Status::Ok();
  std::string message = PQerrorMessage(connection_);
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  return Status::Unavailable("PostgreSQL " + what + " (" + uri_ + "): " + message);
}

bool PostgresDatabase::Broken() const { return PQstatus(connection_) != CONNECTION_OK; }

Status PostgresDatabase::Reconnect() {
  // At most one attempt a second: while the server is away, requests fail fast (503) instead of
  // each waiting for a connect timeout.
  const auto now = std::chrono::steady_clock::now();
  if (last_reconnect_ && now - *last_reconnect_ < std::chrono::seconds(1))
    return ConnectionError("reconnect");
  last_reconnect_ = now;
  ForgetStatements();  // they belonged to the lost session
  PQreset(connection_);
  if (Status s = ConnectionError("reconnect"); !s.ok()) return s;
  return SetUpSession();
}

Status PostgresDatabase::Exec(std::string_view sql) {
  if (Status s = ConnectionError("exec"); !s.ok()) return s;
  Result result(PQexec(connection_, std::string(sql).c_str()));
  const ExecStatusType status = result ? PQresultStatus(result.get()) : PGRES_FATAL_ERROR;
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return Status::Ok();
  if (Status s = ConnectionError("exec"); !s.ok()) return s;
  return Status::Error("exec: " + ResultError(result.get()));
}

StatusOr<std::unique_ptr<PreparedStatement>> PostgresDatabase::PrepareNew(std::string_view sql) {
  if (Status s = ConnectionError("prepare"); !s.ok()) return s;
  int parameters = 0;
  const std::string text = PostgresPlaceholders(sql, &parameters);
  const std::string name = "s" + std::to_string(++statements_);
  Result result(PQprepare(connection_, name.c_str(), text.c_str(), 0, nullptr));
  if (!result || PQresultStatus(result.get()) != PGRES_COMMAND_OK) {
    if (Status s = ConnectionError("prepare"); !s.ok()) return s;
    return Status::Error("prepare '" + std::string(sql) + "': " + ResultError(result.get()));
  }
  return std::unique_ptr<PreparedStatement>(
      std::make_unique<PostgresStatement>(*this, connection_, name, std::string(sql), parameters));
}

Status PostgresDatabase::Begin() { return Exec("BEGIN"); }

Status PostgresDatabase::Commit() {
  if (Status s = ConnectionError("commit"); !s.ok()) return s;
  Result result(PQexec(connection_, "COMMIT"));
  if (result && PQresultStatus(result.get()) == PGRES_COMMAND_OK &&
      std::strcmp(PQcmdStatus(result.get()), "COMMIT") == 0)
    return Status::Ok();
  // An aborted transaction's COMMIT is a ROLLBACK: nothing was written.
  if (Status s = ConnectionError("commit"); !s.ok()) return s;
  Status error =
      Status::Error("commit: " + (result && PQresultStatus(result.get()) == PGRES_COMMAND_OK
                                      ? std::string("the transaction was rolled back")
                                      : ResultError(result.get())));
  Rollback();
  return error;
}

void PostgresDatabase::Rollback() {
  if (PQstatus(connection_) != CONNECTION_OK) return;
  Result result(PQexec(connection_, "ROLLBACK"));
}

}  // namespace scalestudy::store
