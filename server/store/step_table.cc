#include "store/step_table.h"

#include <algorithm>

namespace scalestudy::store {

bool IsPlainSqlName(const std::string& name, bool dotted) {
  const auto plain = [&](char c) {
    return (c >= 'a' && c <= 'z') || c == '_' || (c >= '0' && c <= '9') || (dotted && c == '.');
  };
  return !name.empty() && name.size() <= 63 && !(name[0] >= '0' && name[0] <= '9') &&
         std::all_of(name.begin(), name.end(), plain);
}

StepTableColumn StepIndexColumn() {
  return {"step_index",
          {ValueType::kInteger, "", "the step's place in the participant's plan"},
          StepColumnSource::kStepIndex};
}
StepTableColumn ShownAtColumn(const std::string& what) {
  return {"shown_at",
          {ValueType::kTime, "UTC ISO 8601", "when the server first served " + what},
          StepColumnSource::kShownAt};
}
StepTableColumn AnsweredAtColumn(const std::string& what) {
  return {"answered_at",
          {ValueType::kTime, "UTC ISO 8601", "when the server stored " + what},
          StepColumnSource::kAnsweredAt};
}
StepTableColumn ServerMsColumn() {
  return {"server_ms",
          {ValueType::kInteger, "ms", "first served to answer stored, by the server's clock"},
          StepColumnSource::kServerMs};
}

StepTableColumn BlockPositionColumn() {
  return {
      "block_position",
      {ValueType::kInteger, "", "the block's position in the participant's block order, from 0"}};
}
StepTableColumn BlockIdColumn(const std::string& path) {
  return {"block",
          {ValueType::kText, "", "the block's id in the protocol"},
          StepColumnSource::kPayloadText,
          path};
}

namespace {

bool IsStored(const StepTableColumn& column) {
  return column.source == StepColumnSource::kStored ||
         column.source == StepColumnSource::kUnexported ||
         column.source == StepColumnSource::kJsonMemberName;
}

// The place of `column` among ResultColumns(table), without making the list (a filer looks up
// each cell of each row); none when the table reads no such column.
std::optional<size_t> ResultColumnIndex(const StepTable& table, const std::string& column) {
  size_t at = 0;
  for (const StepTable* part : {&table, table.joined}) {
    if (!part) continue;
    for (const StepTableColumn& c : part->columns) {
      if (!IsStored(c)) continue;
      if ((c.sql.empty() ? c.name : c.sql) == column) return at;
      ++at;
    }
  }
  if (column == "shown_at") return at;
  if (column == "received_at" && table.received_at) return at + 1;
  return std::nullopt;
}

// The cell of column `column` in `row` (cells in ResultColumns' order); null if none.
const Cell* CellOf(const StepTable& table, const std::vector<Cell>& row,
                   const std::string& column) {
  const auto at = ResultColumnIndex(table, column);
  return at && *at < row.size() ? &row[*at] : nullptr;
}

// The rows `statement` gives, each its first `count` cells.
StatusOr<std::vector<std::vector<Cell>>> ReadRows(StatusOr<Statement> statement, int count) {
  if (!statement.ok()) return statement.status();
  std::vector<std::vector<Cell>> rows;
  while (true) {
    auto row = statement->Step();
    if (!row.ok()) return row.status();
    if (!*row) return rows;
    rows.push_back(RowCells(*statement, count));
  }
}

}  // namespace

std::vector<std::string> StoredColumns(const StepTable& table) {
  std::vector<std::string> names;
  for (const StepTableColumn& column : table.columns)
    if (IsStored(column)) names.push_back(column.sql.empty() ? column.name : column.sql);
  return names;
}

StatusOr<std::string> StoredColumnList(const StepTable& table, const std::string& prefix) {
  if (!IsPlainSqlName(table.name))
    return Status::InvalidArgument(table.name, "not a plain SQL name");
  std::string names;
  for (const std::string& column : StoredColumns(table)) {
    if (!IsPlainSqlName(column))
      return Status::InvalidArgument(table.name + "." + column, "not a plain SQL name");
    names += (names.empty() ? "" : ", ") + prefix + column;
  }
  if (!table.rows_by.empty() && !IsPlainSqlName(table.rows_by))
    return Status::InvalidArgument(table.name + ".rows_by", "not a plain SQL name");
  return names;
}

std::vector<std::string> ResultColumns(const StepTable& table) {
  std::vector<std::string> names = StoredColumns(table);
  if (table.joined) {
    const std::vector<std::string> joined = StoredColumns(*table.joined);
    names.insert(names.end(), joined.begin(), joined.end());
  }
  names.push_back("shown_at");
  if (table.received_at) names.push_back("received_at");
  return names;
}

StatusOr<ResultRowsSql> ResultRowsSqlOf(const StepTable& table) {
  auto own = StoredColumnList(table, "t.");
  if (!own.ok()) return own.status();
  ResultRowsSql out{*own, table.name + " t JOIN steps st ON st.id = t.step_id"};
  if (table.joined) {
    auto joined = StoredColumnList(*table.joined, "j.");
    if (!joined.ok()) return joined.status();
    if (!joined->empty()) out.columns += (out.columns.empty() ? "" : ", ") + *joined;
    out.from += " JOIN " + table.joined->name + " j ON j.step_id = t.step_id";
  }
  out.columns += std::string(out.columns.empty() ? "" : ", ") + "st.shown_at";
  if (table.received_at) out.columns += ", t.received_at";
  return out;
}

StatusOr<std::vector<std::vector<Cell>>> LoadParticipantStepRows(Database& db,
                                                                 const StepTable& table,
                                                                 std::int64_t participant_id) {
  auto sql = ResultRowsSqlOf(table);
  if (!sql.ok()) return sql.status();
  return ReadRows(db.Query("SELECT " + sql->columns + " FROM " + sql->from +
                               " WHERE st.participant_id = ? ORDER BY st.step_index" +
                               (table.rows_by.empty() ? "" : ", t." + table.rows_by),
                           participant_id),
                  static_cast<int>(ResultColumns(table).size()));
}

const std::int64_t* IntegerCell(const StepTable& table, const std::vector<Cell>& row,
                                const std::string& column) {
  const Cell* cell = CellOf(table, row, column);
  return cell ? std::get_if<std::int64_t>(cell) : nullptr;
}
const std::string* TextCell(const StepTable& table, const std::vector<Cell>& row,
                            const std::string& column) {
  const Cell* cell = CellOf(table, row, column);
  return cell ? std::get_if<std::string>(cell) : nullptr;
}
std::optional<double> NumberCell(const StepTable& table, const std::vector<Cell>& row,
                                 const std::string& column) {
  const Cell* cell = CellOf(table, row, column);
  if (!cell) return std::nullopt;
  if (const auto* real = std::get_if<double>(cell)) return *real;
  if (const auto* integer = std::get_if<std::int64_t>(cell)) return static_cast<double>(*integer);
  return std::nullopt;
}

StatusOr<std::vector<std::vector<Cell>>> LoadStepTableRows(Database& db, const StepTable& table,
                                                           std::int64_t step_id) {
  auto names = StoredColumnList(table);
  if (!names.ok()) return names.status();
  const int count = static_cast<int>(StoredColumns(table).size());
  if (count == 0) return Status::InvalidArgument(table.name, "stores no columns");
  std::string sql = "SELECT " + *names + " FROM " + table.name + " WHERE step_id = ?";
  if (!table.rows_by.empty()) sql += " ORDER BY " + table.rows_by;
  return ReadRows(db.Query(sql, step_id), count);
}

Status InsertStepTableRow(Database& db, const StepTable& table, std::int64_t step_id,
                          const std::vector<Cell>& cells) {
  const std::vector<std::string> stored = StoredColumns(table);
  if (cells.size() != stored.size())
    return Status::InvalidArgument(table.name, "expected " + std::to_string(stored.size()) +
                                                   " cells, got " + std::to_string(cells.size()));
  auto names = StoredColumnList(table);
  if (!names.ok()) return names.status();
  std::string values = "?";
  for (size_t c = 0; c < stored.size(); ++c) values += ", ?";
  auto statement = db.Prepare("INSERT INTO " + table.name + " (step_id" +
                              (stored.empty() ? "" : ", ") + *names + ") VALUES (" + values + ")");
  if (!statement.ok()) return statement.status();
  if (Status s = statement->Bind(1, step_id); !s.ok()) return s;
  for (size_t c = 0; c < cells.size(); ++c) {
    const int index = static_cast<int>(c) + 2;
    Status s = std::visit(
        [&](const auto& value) -> Status {
          using T = std::decay_t<decltype(value)>;
          if constexpr (std::is_same_v<T, std::monostate>)
            return statement->BindNull(index);
          else
            return statement->Bind(index, value);
        },
        cells[c]);
    if (!s.ok()) return s;
  }
  return statement->Run();
}

}  // namespace scalestudy::store
