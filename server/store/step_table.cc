#include "store/step_table.h"

#include <algorithm>

namespace scalestudy::store {

bool IsPlainSqlName(const std::string& name) {
  return !name.empty() && name.size() <= 63 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || c == '_';
  });
}

Status InsertStepTableRow(Database& db, const StepTable& table, std::int64_t step_id,
                          const std::vector<Cell>& cells) {
  if (cells.size() != table.columns.size())
    return Status::InvalidArgument(table.name, "expected " + std::to_string(table.columns.size()) +
                                                   " cells, got " + std::to_string(cells.size()));
  if (!IsPlainSqlName(table.name))
    return Status::InvalidArgument(table.name, "not a plain SQL name");
  std::string names = "step_id", values = "?";
  for (const StepTableColumn& column : table.columns) {
    if (!IsPlainSqlName(column.name))
      return Status::InvalidArgument(table.name + "." + column.name, "not a plain SQL name");
    names += ", " + column.name;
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
