// The few places where SQLite's and PostgreSQL's SQL differ, spelled once: the store writes its
// statements with these pieces, so each statement is written once for both backends. Everything
// else the store uses is common SQL (RETURNING, ON CONFLICT DO NOTHING, CASE, COALESCE).
//
// Times are stored as UTC ISO 8601 text with milliseconds ("2026-12-20T15:04:05.123Z") in both.
#ifndef SERVER_STORE_SQL_DIALECT_H_
#define SERVER_STORE_SQL_DIALECT_H_

#include <string>
#include <string_view>

namespace scalestudy::store {

enum class Dialect { kSqlite, kPostgres };

std::string_view ToString(Dialect dialect);  // "sqlite", "postgresql"

class SqlDialect {
 public:
  static const SqlDialect& For(Dialect dialect);

  Dialect dialect() const { return dialect_; }
  // The current time as stored text (SQLite: strftime; PostgreSQL: the schema's
  // scalestudy_now(), migration 0001).
  std::string Now() const;
  // Milliseconds from the stored time `from` to `to` (both SQL expressions), an exact integer:
  // durations computed from it with integer arithmetic come out the same, to the last digit, on
  // both backends (real-number arithmetic on julian days would not).
  std::string MillisecondsBetween(std::string_view from, std::string_view to) const;
  // The text at `path` (keys separated by '.', e.g. "query.block.id") of the JSON text in
  // `column`; NULL when absent.
  std::string JsonText(std::string_view column, std::string_view path) const;
  // The number at `key` of the JSON text in `column` (an integer when it is one); NULL when
  // absent or not a number.
  std::string JsonNumber(std::string_view column, std::string_view key) const;
  // The texts of `value` over a group, joined by `separator` (a SQL string literal), in the order
  // of `order_by` (SQLite: the rows' order, which the caller's subquery fixes).
  std::string GroupConcat(std::string_view value, std::string_view separator,
                          std::string_view order_by) const;
  // The stored-time text of `milliseconds` since the Unix epoch (a number; its fraction is
  // dropped).
  std::string TimeOfEpochMs(std::string_view milliseconds) const;
  // A non-negative number without its fraction, as an integer: the same on both backends
  // (SQLite's CAST truncates, PostgreSQL's rounds).
  std::string WholeNumber(std::string_view number) const;

 private:
  explicit SqlDialect(Dialect dialect) : dialect_(dialect) {}
  Dialect dialect_;
};

// `sql` with the store's placeholders (`?` in order, `?N` numbered) as PostgreSQL's `$N`; the
// text of string literals and quoted identifiers is left alone. The number of parameters is
// set in `*count` when given.
std::string PostgresPlaceholders(std::string_view sql, int* count = nullptr);

}  // namespace scalestudy::store

#endif  // SERVER_STORE_SQL_DIALECT_H_
