#include "store/step_table.h"

#include <algorithm>

namespace scalestudy::store {

bool IsPlainSqlName(const std::string& name) {
  return !name.empty() && name.size() <= 63 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || c == '_';
  });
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

std::vector<std::string> StoredColumns(const StepTable& table) {
  std::vector<std::string> names;
  for (const StepTableColumn& column : table.columns)
    if (column.source == StepColumnSource::kStored ||
        column.source == StepColumnSource::kJsonMemberName)
      names.push_back(column.sql.empty() ? column.name : column.sql);
  return names;
}

Status InsertStepTableRow(Database& db, const StepTable& table, std::int64_t step_id,
                          const std::vector<Cell>& cells) {
  const std::vector<std::string> stored = StoredColumns(table);
  if (cells.size() != stored.size())
    return Status::InvalidArgument(table.name, "expected " + std::to_string(stored.size()) +
                                                   " cells, got " + std::to_string(cells.size()));
  if (!IsPlainSqlName(table.name))
    return Status::InvalidArgument(table.name, "not a plain SQL name");
  std::string names = "step_id", values = "?";
  for (const std::string& column : stored) {
    if (!IsPlainSqlName(column))
      return Status::InvalidArgument(table.name + "." + column, "not a plain SQL name");
    names += ", " + column;
    values += ", ?";
  }
  auto statement =
      db.Prepare("INSERT INTO " + table.name + " (" + names + ") VALUES (" + values + ")");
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
