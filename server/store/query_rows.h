// Reading result rows into values, for the store's own statements (not a public interface).
#ifndef SERVER_STORE_QUERY_ROWS_H_
#define SERVER_STORE_QUERY_ROWS_H_

#include <optional>
#include <string>
#include <vector>

#include "store/database.h"

namespace scalestudy::store {

inline std::optional<std::string> OptionalText(const Statement& s, int column) {
  if (s.ColumnIsNull(column)) return std::nullopt;
  return s.ColumnText(column);
}

// Runs a query expected to return at most one row; `read` turns the row into T.
template <typename T, typename Read>
StatusOr<std::optional<T>> QueryOne(StatusOr<Statement> statement, Read read) {
  if (!statement.ok()) return statement.status();
  auto row = statement->Step();
  if (!row.ok()) return row.status();
  if (!*row) return std::optional<T>();
  return std::optional<T>(read(*statement));
}

template <typename T, typename Read>
StatusOr<std::vector<T>> QueryAll(StatusOr<Statement> statement, Read read) {
  if (!statement.ok()) return statement.status();
  std::vector<T> rows;
  while (true) {
    auto row = statement->Step();
    if (!row.ok()) return row.status();
    if (!*row) return rows;
    rows.push_back(read(*statement));
  }
}

}  // namespace scalestudy::store

#endif  // SERVER_STORE_QUERY_ROWS_H_
