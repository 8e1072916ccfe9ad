#include "store/sql_dialect.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

namespace scalestudy::store {
namespace {

std::string Text(std::string_view piece) { return std::string(piece); }

}  // namespace

std::string_view ToString(Dialect dialect) {
  return dialect == Dialect::kSqlite ? "sqlite" : "postgresql";
}

const SqlDialect& SqlDialect::For(Dialect dialect) {
  static const SqlDialect sqlite(Dialect::kSqlite), postgres(Dialect::kPostgres);
  return dialect == Dialect::kSqlite ? sqlite : postgres;
}

std::string SqlDialect::Now() const {
  if (dialect_ == Dialect::kSqlite) return "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";
  return "scalestudy_now()";
}

std::string SqlDialect::MillisecondsBetween(std::string_view from, std::string_view to) const {
  if (dialect_ == Dialect::kSqlite) {
    // Whole seconds from strftime, milliseconds from the text ("...:SS.mmmZ": characters 21-23).
    auto seconds = [](std::string_view t) {
      return "CAST(strftime('%s', " + Text(t) + ") AS INTEGER)";
    };
    auto millis = [](std::string_view t) {
      return "CAST(substr(" + Text(t) + ", 21, 3) AS INTEGER)";
    };
    return "((" + seconds(to) + " - " + seconds(from) + ") * 1000 + " + millis(to) + " - " +
           millis(from) + ")";
  }
  return "CAST(EXTRACT(EPOCH FROM (CAST(" + Text(to) + " AS timestamptz) - CAST(" + Text(from) +
         " AS timestamptz))) * 1000 AS bigint)";
}

std::string SqlDialect::JsonText(std::string_view column, std::string_view path) const {
  if (dialect_ == Dialect::kSqlite)
    return "json_extract(" + Text(column) + ", '$." + Text(path) + "')";
  std::string keys(path);
  std::replace(keys.begin(), keys.end(), '.', ',');
  return "(CAST(" + Text(column) + " AS jsonb) #>> '{" + keys + "}')";
}

std::string SqlDialect::JsonNumber(std::string_view column, std::string_view key) const {
  if (dialect_ == Dialect::kSqlite)
    return "(CASE WHEN json_type(" + Text(column) + ", '$." + Text(key) +
           "') IN ('integer', 'real') THEN json_extract(" + Text(column) + ", '$." + Text(key) +
           "') END)";
  const std::string field = "CAST(" + Text(column) + " AS jsonb) -> '" + Text(key) + "'";
  return "(CASE WHEN jsonb_typeof(" + field + ") = 'number' THEN CAST(CAST(" + Text(column) +
         " AS jsonb) ->> '" + Text(key) + "' AS numeric) END)";
}

std::string SqlDialect::GroupConcat(std::string_view value, std::string_view separator,
                                    std::string_view order_by) const {
  if (dialect_ == Dialect::kSqlite)
    return "group_concat(" + Text(value) + ", " + Text(separator) + ")";
  return "string_agg(CAST(" + Text(value) + " AS text), " + Text(separator) + " ORDER BY " +
         Text(order_by) + ")";
}

std::string SqlDialect::WholeNumber(std::string_view number) const {
  return dialect_ == Dialect::kSqlite ? "CAST(" + Text(number) + " AS INTEGER)"  // truncates
                                      : "CAST(floor(" + Text(number) + ") AS bigint)";
}

std::string SqlDialect::TimeOfEpochMs(std::string_view milliseconds) const {
  // Whole milliseconds first, then the date of their seconds and the three digits after them:
  // the same text on both backends, whatever their rounding of fractions.
  const std::string ms = WholeNumber(milliseconds);
  if (dialect_ == Dialect::kSqlite)
    return "(strftime('%Y-%m-%dT%H:%M:%S', " + ms +
           " / 1000, 'unixepoch') || '.' || substr('00' || (" + ms + " % 1000), -3) || 'Z')";
  return "(to_char(to_timestamp(" + ms +
         " / 1000) AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS') || "
         "'.' || lpad(CAST(" +
         ms + " % 1000 AS text), 3, '0') || 'Z')";
}

std::string PostgresPlaceholders(std::string_view sql, int* count) {
  std::string out;
  out.reserve(sql.size() + 16);
  int next = 0, highest = 0;
  char quote = 0;  // inside '...' or "..."
  for (size_t i = 0; i < sql.size(); ++i) {
    const char c = sql[i];
    if (quote != 0) {
      out += c;
      if (c == quote) quote = 0;  // a doubled quote closes and reopens: same result
      continue;
    }
    if (c == '\'' || c == '"') {
      quote = c;
      out += c;
      continue;
    }
    if (c != '?') {
      out += c;
      continue;
    }
    size_t end = i + 1;
    while (end < sql.size() && std::isdigit(static_cast<unsigned char>(sql[end]))) ++end;
    const int index =
        end > i + 1 ? std::atoi(std::string(sql.substr(i + 1, end - i - 1)).c_str()) : ++next;
    highest = std::max(highest, index);
    out += "$" + std::to_string(index);
    i = end - 1;
  }
  if (count != nullptr) *count = highest;
  return out;
}

}  // namespace scalestudy::store
