#include "export/table_formats.h"

#include <algorithm>
#include <charconv>
#include <map>
#include <string_view>

namespace scalestudy::exporting {
namespace {

constexpr char kWideTableName[] = "participants_wide";

using nlohmann::json;

int ColumnIndex(const store::Table& table, const std::string& name) {
  const auto it = std::find(table.columns.begin(), table.columns.end(), name);
  return it == table.columns.end() ? -1 : static_cast<int>(it - table.columns.begin());
}

bool IsJsonColumn(const std::string& name) {
  return name == "meta" || name == "response" || name == "payload" || name == "posterior_mean_w";
}

}  // namespace

std::string CellText(const store::Cell& cell) {
  if (std::holds_alternative<std::int64_t>(cell))
    return std::to_string(std::get<std::int64_t>(cell));
  if (std::holds_alternative<double>(cell)) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), std::get<double>(cell));
    return std::string(buffer, result.ptr);
  }
  if (std::holds_alternative<std::string>(cell)) return std::get<std::string>(cell);
  return "";
}

std::string NeutralisedText(const std::string& text) {
  if (!text.empty() && std::string_view("=+-@\t\r").find(text.front()) != std::string::npos)
    return "'" + text;
  return text;
}

void WriteCsv(const store::Table& table, std::ostream& out, bool byte_order_mark) {
  if (byte_order_mark) out << "\xEF\xBB\xBF";
  auto field = [&out](const std::string& text) {
    if (text.find_first_of(",\"\r\n") == std::string::npos) {
      out << text;
      return;
    }
    out << '"';
    for (char c : text) {
      if (c == '"') out << '"';
      out << c;
    }
    out << '"';
  };
  for (size_t c = 0; c < table.columns.size(); ++c) {
    if (c) out << ',';
    field(table.columns[c]);
  }
  out << "\r\n";
  for (const auto& row : table.rows) {
    for (size_t c = 0; c < row.size(); ++c) {
      if (c) out << ',';
      const bool text = std::holds_alternative<std::string>(row[c]);
      field(text ? NeutralisedText(std::get<std::string>(row[c])) : CellText(row[c]));
    }
    out << "\r\n";
  }
}

namespace {

// A family's columns (store::WideColumns) in its order, with their codebook entries, and each
// participant's value of each.
struct WideFamily {
  std::map<std::vector<store::Cell>, std::pair<std::string, store::ColumnDoc>> columns;
  std::map<std::pair<std::int64_t, std::string>, store::Cell> values;  // (participant, column)
};

// `family`'s columns from the rows of `table`; none when it lacks one of the family's columns.
WideFamily CollectWideFamily(const store::Table& table, const store::WideColumns& family) {
  WideFamily out;
  const int participant = ColumnIndex(table, "participant");
  const int value = ColumnIndex(table, family.value);
  std::vector<int> keys;
  for (const std::string& key : family.keys) keys.push_back(ColumnIndex(table, key));
  if (participant < 0 || value < 0 || !family.name || !family.doc ||
      std::find(keys.begin(), keys.end(), -1) != keys.end())
    return out;
  for (const auto& row : table.rows) {
    std::vector<store::Cell> key_cells;
    for (int key : keys) key_cells.push_back(row[static_cast<size_t>(key)]);
    const std::string name = family.name(key_cells);
    const std::vector<store::Cell> order =
        family.ordered_by_keys ? key_cells : std::vector<store::Cell>{name};
    out.columns.try_emplace(order, name, family.doc(key_cells));
    const auto* id = std::get_if<std::int64_t>(&row[static_cast<size_t>(participant)]);
    if (id) out.values[{*id, name}] = row[static_cast<size_t>(value)];
  }
  return out;
}

// The exported tables of `kinds` that fill wide columns, in the order of `tables`.
std::vector<std::pair<const store::Table*, const store::WideColumns*>> WideSources(
    const std::vector<store::Table>& tables, const store::StepKinds& kinds) {
  std::vector<std::pair<const store::Table*, const store::WideColumns*>> sources;
  for (const store::Table& table : tables)
    for (const store::StepTable* step_table : kinds.tables)
      if (step_table->exported && step_table->name == table.name)
        for (const store::WideColumns& family : step_table->wide)
          sources.emplace_back(&table, &family);
  return sources;
}

}  // namespace

store::Table WideTable(
    const store::Table& participants,
    const std::vector<std::pair<const store::Table*, const store::WideColumns*>>& sources) {
  store::Table wide{kWideTableName,
                    participants.columns,
                    {},
                    "one row per participant: the participants table's columns, then each "
                    "query's answer, each rating and each survey field's answer",
                    participants.docs};
  wide.docs.resize(wide.columns.size());
  std::vector<std::string> extra;
  std::map<std::pair<std::int64_t, std::string>, store::Cell> values;
  for (const auto& [table, family] : sources) {
    WideFamily collected = CollectWideFamily(*table, *family);
    for (auto& [order, column] : collected.columns) {
      extra.push_back(column.first);
      wide.docs.push_back(std::move(column.second));
    }
    values.merge(collected.values);
  }
  wide.columns.insert(wide.columns.end(), extra.begin(), extra.end());
  const int p_participant = ColumnIndex(participants, "participant");
  for (const auto& row : participants.rows) {
    std::vector<store::Cell> out = row;
    const std::int64_t id = std::get<std::int64_t>(row[p_participant]);
    for (const auto& column : extra) {
      const auto it = values.find({id, column});
      out.push_back(it == values.end() ? store::Cell{} : it->second);
    }
    wide.rows.push_back(std::move(out));
  }
  return wide;
}

json TablesJson(const std::vector<store::Table>& tables) {
  json out = json::object();
  for (const auto& table : tables) {
    json rows = json::array();
    for (const auto& row : table.rows) {
      json object = json::object();
      for (size_t c = 0; c < table.columns.size(); ++c) {
        const store::Cell& cell = row[c];
        if (std::holds_alternative<std::int64_t>(cell)) {
          object[table.columns[c]] = std::get<std::int64_t>(cell);
        } else if (std::holds_alternative<double>(cell)) {
          object[table.columns[c]] = std::get<double>(cell);
        } else if (std::holds_alternative<std::string>(cell)) {
          const std::string& text = std::get<std::string>(cell);
          json parsed = IsJsonColumn(table.columns[c]) ? json::parse(text, nullptr, false)
                                                       : json(json::value_t::discarded);
          object[table.columns[c]] = parsed.is_discarded() ? json(text) : parsed;
        } else {
          object[table.columns[c]] = nullptr;
        }
      }
      rows.push_back(std::move(object));
    }
    out[table.name] = std::move(rows);
  }
  return out;
}

void InsertWideTableName(std::vector<std::string>& names, const store::StepKinds& kinds) {
  const auto participants = std::find(names.begin(), names.end(), "participants");
  if (participants == names.end()) return;
  const bool filled = std::any_of(kinds.tables.begin(), kinds.tables.end(), [&](const auto* t) {
    return t->exported && !t->wide.empty() &&
           std::find(names.begin(), names.end(), t->name) != names.end();
  });
  if (filled) names.insert(participants + 1, kWideTableName);
}

void InsertWideTable(std::vector<store::Table>& tables, const store::StepKinds& kinds) {
  const auto participants = std::find_if(
      tables.begin(), tables.end(), [](const store::Table& t) { return t.name == "participants"; });
  if (participants == tables.end()) return;
  const auto sources = WideSources(tables, kinds);
  if (sources.empty()) return;
  store::Table wide = WideTable(*participants, sources);
  tables.insert(participants + 1, std::move(wide));
}

}  // namespace scalestudy::exporting
