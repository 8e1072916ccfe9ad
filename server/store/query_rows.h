// Reading result rows into values, for the store's own statements (not a public interface).
#ifndef SERVER_STORE_QUERY_ROWS_H_
#define SERVER_STORE_QUERY_ROWS_H_

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "store/database.h"

namespace scalestudy::store {

inline std::optional<std::string> OptionalText(const Statement& s, int column) {
  if (s.ColumnIsNull(column)) return std::nullopt;
  return s.ColumnText(column);
}

// A stored word read back into its enum (vocabulary/vocabulary.h); a word the vocabulary does not
// know means the database was changed outside the server (the schema's CHECKs allow only known
// words).
template <typename Parse>
auto ColumnWord(const Statement& s, int column, Parse parse) -> decltype(parse("")) {
  auto value = parse(s.ColumnText(column));
  if (!value.ok()) return Status::Error("the database holds an " + value.status().message());
  return value;
}

namespace internal {
// `read`'s result as a StatusOr<T>: reads that cannot fail return T, others StatusOr<T>.
template <typename T, typename Result>
StatusOr<T> AsStatusOr(Result&& result) {
  return StatusOr<T>(std::forward<Result>(result));
}
}  // namespace internal

// Runs a query expected to return at most one row; `read` turns the row into T (or into
// StatusOr<T> when a column may not convert).
template <typename T, typename Read>
StatusOr<std::optional<T>> QueryOne(StatusOr<Statement> statement, Read read) {
  if (!statement.ok()) return statement.status();
  auto row = statement->Step();
  if (!row.ok()) return row.status();
  if (!*row) return std::optional<T>();
  StatusOr<T> value = internal::AsStatusOr<T>(read(*statement));
  if (!value.ok()) return value.status();
  return std::optional<T>(std::move(value).value());
}

template <typename T, typename Read>
StatusOr<std::vector<T>> QueryAll(StatusOr<Statement> statement, Read read) {
  if (!statement.ok()) return statement.status();
  std::vector<T> rows;
  while (true) {
    auto row = statement->Step();
    if (!row.ok()) return row.status();
    if (!*row) return rows;
    StatusOr<T> value = internal::AsStatusOr<T>(read(*statement));
    if (!value.ok()) return value.status();
    rows.push_back(std::move(value).value());
  }
}

// The integer in the first column of a query's one row (a count), 0 without a row.
inline StatusOr<std::int64_t> QueryInt(StatusOr<Statement> statement) {
  auto value = QueryOne<std::int64_t>(std::move(statement),
                                      [](const Statement& s) { return s.ColumnInt(0); });
  if (!value.ok()) return value.status();
  return value->value_or(0);
}

}  // namespace scalestudy::store

#endif  // SERVER_STORE_QUERY_ROWS_H_
