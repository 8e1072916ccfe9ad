#include "export/table_formats.h"

#include <algorithm>
#include <charconv>
#include <map>
#include <set>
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

// The wide table's extra columns, in a stable order (by block id, then query index; then the
// ratings; then the survey fields, by kind and field id), and each participant's value of each.
struct WideColumns {
  std::set<std::pair<std::string, std::int64_t>> queries;  // (block, query index)
  std::set<std::string> ratings, surveys;
  std::map<std::pair<std::int64_t, std::string>, store::Cell> values;  // (participant, column)
};

WideColumns CollectWideColumns(const store::Table& answers, const store::Table& ratings,
                               const store::Table& surveys) {
  const int a_participant = ColumnIndex(answers, "participant"),
            a_block = ColumnIndex(answers, "block"), a_index = ColumnIndex(answers, "query_index"),
            a_response = ColumnIndex(answers, "response");
  const int r_participant = ColumnIndex(ratings, "participant"),
            r_block = ColumnIndex(ratings, "block"), r_rating = ColumnIndex(ratings, "rating");
  const int v_participant = ColumnIndex(surveys, "participant"),
            v_kind = ColumnIndex(surveys, "kind"), v_field = ColumnIndex(surveys, "field"),
            v_value = ColumnIndex(surveys, "value");
  WideColumns out;
  for (const auto& row : answers.rows) {
    const std::string column = CellText(row[a_block]) + "_q" + CellText(row[a_index]);
    out.queries.insert({CellText(row[a_block]), std::get<std::int64_t>(row[a_index])});
    out.values[{std::get<std::int64_t>(row[a_participant]), column}] = row[a_response];
  }
  for (const auto& row : ratings.rows) {
    const std::string column = CellText(row[r_block]) + "_rating";
    out.ratings.insert(column);
    out.values[{std::get<std::int64_t>(row[r_participant]), column}] = row[r_rating];
  }
  if (v_participant >= 0 && v_kind >= 0 && v_field >= 0 && v_value >= 0) {
    for (const auto& row : surveys.rows) {
      const std::string column = CellText(row[v_kind]) + "_" + CellText(row[v_field]);
      out.surveys.insert(column);
      out.values[{std::get<std::int64_t>(row[v_participant]), column}] = row[v_value];
    }
  }
  return out;
}

// The extra columns' names, in order, their codebook entries appended to `docs`.
std::vector<std::string> WideColumnNames(const WideColumns& columns,
                                         std::vector<store::ColumnDoc>& docs) {
  std::vector<std::string> names;
  for (const auto& [block, index] : columns.queries) {
    names.push_back(block + "_q" + std::to_string(index));
    docs.push_back({store::ValueType::kNumber,
                    "",
                    "the answer to query " + std::to_string(index) + " (from 0) of block " + block +
                        ", in [-1, 1]; > 0 prefers A",
                    {}});
  }
  for (const auto& column : columns.ratings) {
    names.push_back(column);
    docs.push_back({store::ValueType::kInteger,
                    "",
                    "the rating (1 .. 5) of block " +
                        column.substr(0, column.size() - std::string("_rating").size()) +
                        "'s learned optimum",
                    {"1", "2", "3", "4", "5"}});
  }
  for (const auto& column : columns.surveys) {
    names.push_back(column);
    const bool form = column.rfind("form_", 0) == 0;
    docs.push_back({store::ValueType::kText,
                    "",
                    "the answer to field " + column.substr(column.find('_') + 1) + " of the " +
                        (form ? "preference form" : "post-survey") + " (surveys.csv's value)",
                    {}});
  }
  return names;
}

}  // namespace

store::Table WideTable(const store::Table& participants, const store::Table& answers,
                       const store::Table& ratings, const store::Table& surveys) {
  store::Table wide{kWideTableName,
                    participants.columns,
                    {},
                    "one row per participant: the participants table's columns, then each "
                    "query's answer, each rating and each survey field's answer",
                    participants.docs};
  wide.docs.resize(wide.columns.size());
  const WideColumns columns = CollectWideColumns(answers, ratings, surveys);
  const std::vector<std::string> extra = WideColumnNames(columns, wide.docs);
  wide.columns.insert(wide.columns.end(), extra.begin(), extra.end());
  const int p_participant = ColumnIndex(participants, "participant");
  for (const auto& row : participants.rows) {
    std::vector<store::Cell> out = row;
    const std::int64_t id = std::get<std::int64_t>(row[p_participant]);
    for (const auto& column : extra) {
      const auto it = columns.values.find({id, column});
      out.push_back(it == columns.values.end() ? store::Cell{} : it->second);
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

void InsertWideTableName(std::vector<std::string>& names) {
  const auto has = [&](const char* name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  if (!has("participants") || !has("answers") || !has("ratings")) return;
  names.insert(std::find(names.begin(), names.end(), "participants") + 1, kWideTableName);
}

void InsertWideTable(std::vector<store::Table>& tables) {
  auto find = [&](const std::string& name) {
    return std::find_if(tables.begin(), tables.end(),
                        [&](const store::Table& t) { return t.name == name; });
  };
  const auto participants = find("participants"), answers = find("answers"),
             ratings = find("ratings"), surveys = find("surveys");
  if (participants == tables.end() || answers == tables.end() || ratings == tables.end()) return;
  store::Table wide = WideTable(*participants, *answers, *ratings,
                                surveys == tables.end() ? store::Table{} : *surveys);
  tables.insert(participants + 1, std::move(wide));
}

}  // namespace scalestudy::exporting
