#include "store/study_export.h"

#include <algorithm>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>

#include "store/participant_timing.h"
#include "store/step_table.h"
#include "vocabulary/vocabulary.h"

namespace scalestudy::store {

std::string_view ToString(ValueType type) {
  switch (type) {
    case ValueType::kInteger:
      return "integer";
    case ValueType::kNumber:
      return "number";
    case ValueType::kText:
      return "text";
    case ValueType::kBoolean:
      return "boolean";
    case ValueType::kTime:
      return "time";
    case ValueType::kJson:
      return "json";
  }
  return "";
}

namespace {

// A column of an export: the SQL that computes it and what it holds. Its name and doc are the
// table's column and codebook entry.
struct Column {
  std::string name;
  std::string sql;
  ColumnDoc doc;
};

ColumnDoc IntegerDoc(std::string description, std::string unit = "") {
  return {ValueType::kInteger, std::move(unit), std::move(description), {}};
}
ColumnDoc NumberDoc(std::string description, std::string unit = "") {
  return {ValueType::kNumber, std::move(unit), std::move(description), {}};
}
ColumnDoc TextDoc(std::string description) {
  return {ValueType::kText, "", std::move(description), {}};
}
ColumnDoc BooleanDoc(std::string description) {
  return {ValueType::kBoolean, "", std::move(description), {"0", "1"}};
}
ColumnDoc TimeDoc(std::string description) {
  return {ValueType::kTime, "UTC ISO 8601", std::move(description), {}};
}
ColumnDoc JsonDoc(std::string description) {
  return {ValueType::kJson, "", std::move(description), {}};
}
template <typename Enum>
ColumnDoc WordDoc(std::string description) {
  return {ValueType::kText, "", std::move(description), study::WordsOf<Enum>()};
}
ColumnDoc WordDoc(std::string description, std::vector<std::string> words) {
  return {ValueType::kText, "", std::move(description), std::move(words)};
}

}  // namespace

std::vector<Cell> RowCells(const Statement& statement, int count) {
  std::vector<Cell> values;
  for (int c = 0; c < count; ++c) {
    switch (statement.Type(c)) {
      case ColumnType::kNull:
        values.emplace_back(std::monostate{});
        break;
      case ColumnType::kInteger:
        values.emplace_back(statement.ColumnInt(c));
        break;
      case ColumnType::kReal:
        values.emplace_back(statement.ColumnDouble(c));
        break;
      default:
        values.emplace_back(statement.ColumnText(c));
        break;
    }
  }
  return values;
}

namespace {

// Runs SELECT <columns' SQL> <from> with the study's id as its one parameter.
StatusOr<Table> Run(Database& db, const std::string& study_id, const std::string& name,
                    const std::string& description, const std::vector<Column>& columns,
                    const std::string& from) {
  std::string sql = "SELECT ";
  Table table{name, {}, {}, description, {}};
  for (const Column& c : columns) {
    sql += (table.columns.empty() ? "" : ", ") + c.sql;
    table.columns.push_back(c.name);
    table.docs.push_back(c.doc);
  }
  auto statement = db.Query(sql + " " + from, study_id);
  if (!statement.ok()) return statement.status();
  while (true) {
    auto row = statement->Step();
    if (!row.ok()) return row.status();
    if (!*row) return table;
    std::vector<Cell> values = RowCells(*statement, static_cast<int>(columns.size()));
    table.rows.push_back(std::move(values));
  }
}

const Column kCompleted{"completed", "(CASE WHEN p.status = 'completed' THEN 1 ELSE 0 END)",
                        BooleanDoc("1 when the participant completed the study")};
const Column kPreview{
    "preview", "p.preview",
    BooleanDoc("1 for a participant of the preview link (an experimenter's run)")};
const Column kProtocolVersion{"protocol_version", "p.protocol_version",
                              IntegerDoc("the protocol version the participant was served "
                                         "(protocol_versions.csv holds its text)")};
const Column kParticipant{"participant", "p.id",
                          IntegerDoc("the participant's id in this database (registration order)")};
const Column kProlificPid{"prolific_pid", "p.prolific_pid",
                          TextDoc("the Prolific participant id (PROLIFIC_PID), when given")};
const Column kCondition{"condition", "p.condition_id",
                        TextDoc("the between-subject condition's id (empty without conditions)")};

// Who a row of the answers and participants tables belongs to: the participant's id, study,
// label, recruitment ids and between-subject condition, first in both (participants aliased p).
std::vector<Column> WithParticipantIds(std::initializer_list<Column> columns) {
  std::vector<Column> out = {
      kParticipant,
      {"study", "p.study_id", TextDoc("the study's id (the protocol's study.id)")},
      {"label", "p.label", TextDoc("a label given at registration (bots: bot)")},
      kProlificPid,
      {"prolific_study_id", "p.prolific_study_id", TextDoc("Prolific's STUDY_ID, when given")},
      {"prolific_session_id", "p.prolific_session_id",
       TextDoc("Prolific's SESSION_ID, when given")},
      {"mturk_worker_id", "p.mturk_worker_id", TextDoc("MTurk's workerId, when given")},
      {"mturk_assignment_id", "p.mturk_assignment_id", TextDoc("MTurk's assignmentId, when given")},
      kCondition};
  out.insert(out.end(), columns);
  return out;
}

// The short rows' participant columns (ratings, quiz attempts, checks, events, surveys).
std::vector<Column> WithShortIds(std::initializer_list<Column> columns) {
  std::vector<Column> out = {kParticipant, kProlificPid, kCondition, kCompleted};
  out.insert(out.end(), columns);
  return out;
}

}  // namespace

namespace {

// A kind's column of the participants' export, and the column it follows (empty: user_agent).
struct PlacedColumn {
  Column column;
  std::string after;
};

// The kinds' counts of a participant's rows (StepTable::participant_counts), in their order.
StatusOr<std::vector<PlacedColumn>> ParticipantCounts(const StepKinds& kinds) {
  std::vector<PlacedColumn> columns;
  for (const StepTable* table : kinds.tables) {
    for (const ParticipantCount& count : table->participant_counts) {
      if (!IsPlainSqlName(table->name) || !IsPlainSqlName(count.name) ||
          (!count.where.empty() && !IsPlainSqlName(count.where)))
        return Status::InvalidArgument(table->name + "." + count.name, "not a plain SQL name");
      std::string sql = "(SELECT COUNT(*) FROM " + table->name +
                        " t JOIN steps s ON s.id = t.step_id WHERE s.participant_id = p.id";
      if (!count.where.empty())
        sql += " AND t." + count.where + " = " + std::to_string(count.equals);
      columns.push_back({{count.name, sql + ")", IntegerDoc(count.description)}, count.after});
    }
  }
  return columns;
}

}  // namespace

StatusOr<Table> ExportParticipants(Database& db, const std::string& study_id,
                                   const StepKinds& kinds) {
  const SqlDialect& sql = db.sql();
  auto counts = ParticipantCounts(kinds);
  if (!counts.ok()) return counts.status();
  std::vector<Column> columns = WithParticipantIds(
      {{"status", "p.status", WordDoc<study::ParticipantStatus>("where the participant is")},
       kCompleted,
       {"counterbalance_slot", "p.counterbalance_slot",
        IntegerDoc("the registration slot that chose the condition and block order")},
       {"block_order",
        "(SELECT " + sql.GroupConcat("block_index", "' '", "position") +
            " FROM (SELECT block_index, position FROM block_assignments b WHERE b.participant_id "
            "= p.id ORDER BY position) AS blocks)",
        TextDoc("the protocol's block indices in the order shown, space separated")},
       {"current_step", "p.current_step", IntegerDoc("the index of the step shown now")},
       {"created_at", "p.created_at", TimeDoc("registration")},
       {"last_seen_at", "p.last_seen_at", TimeDoc("the participant's last request")},
       {"completed_at", "p.completed_at", TimeDoc("completion")},
       {"user_agent", "p.user_agent", TextDoc("the browser's User-Agent, when stored")}});
  // The kinds' columns, then their counts, each after its column and the ones already placed
  // there (the kinds' order).
  std::vector<PlacedColumn> placed_columns;
  for (const ParticipantColumn& c : kinds.participant_columns) {
    if (!IsPlainSqlName(c.name) || !IsPlainSqlName(c.column))
      return Status::InvalidArgument(c.name, "not a plain SQL name");
    placed_columns.push_back({{c.name, "p." + c.column, c.doc}, c.after});
  }
  placed_columns.insert(placed_columns.end(), counts->begin(), counts->end());
  std::map<std::string, size_t> placed;
  for (PlacedColumn& count : placed_columns) {
    const std::string after = count.after.empty() ? "user_agent" : count.after;
    const auto at = std::find_if(columns.begin(), columns.end(),
                                 [&](const Column& c) { return c.name == after; });
    if (at == columns.end())
      return Status::InvalidArgument(count.column.name, "follows no participants' column " + after);
    const auto offset = static_cast<std::ptrdiff_t>(placed[after]++);
    columns.insert(at + 1 + offset, std::move(count.column));
  }
  columns.insert(columns.end(),
                 {{"seconds_to_complete", SecondsToCompleteSql(sql),
                   NumberDoc("registration to completion, to 0.1 s", "s")},
                  {"block_seconds", BlockSecondsSql(sql, kinds.block_questions),
                   TextDoc("seconds per block in the order shown, space separated (first query "
                           "shown to last answered)")},
                  kPreview,
                  kProtocolVersion});
  return Run(db, study_id, "participants", "one row per participant", columns,
             "FROM participants p WHERE p.study_id = ? ORDER BY p.id");
}

StatusOr<Table> ExportClientEvents(Database& db, const std::string& study_id,
                                   const StepKinds& kinds) {
  const std::vector<Column> columns = WithShortIds(
      {{"step_index", "s.step_index", IntegerDoc("the step the page showed, from 0")},
       {"step_kind", "s.kind", WordDoc("the kind of that step", kinds.words)},
       {"kind", "e.kind", WordDoc<study::ClientEventKind>("what happened in the page")},
       {"payload", "e.payload_json", JsonDoc("the event's details")},
       {"client_time", db.sql().TimeOfEpochMs("e.client_time_ms"),
        TimeDoc("when it happened, by the browser's clock")},
       {"client_time_ms", db.sql().WholeNumber("e.client_time_ms"),
        IntegerDoc("the same, in milliseconds since the Unix epoch", "ms")},
       {"received_at", "e.received_at", TimeDoc("when the server stored it")},
       {"tab", "e.tab", TextDoc("the browser tab's random id (several tabs: several ids)")},
       {"seq", "e.seq", IntegerDoc("the event's number within its tab")},
       kPreview,
       kProtocolVersion});
  return Run(db, study_id, "client_events",
             "one row per event the page reported (visibility, focus, reloads, replays, ...)",
             columns,
             "FROM client_events e JOIN participants p ON p.id = e.participant_id LEFT JOIN "
             "steps s ON s.id = e.step_id WHERE p.study_id = ? ORDER BY p.id, e.id");
}

StatusOr<Table> ExportStudy(Database& db, const std::string& study_id) {
  const std::vector<Column> columns = {
      {"study", "id", TextDoc("the study's id")},
      {"title", "title", TextDoc("the study's title")},
      {"protocol_sha256", "protocol_sha256", TextDoc("the SHA-256 of its current protocol text")},
      {"feature_normalization",
       "COALESCE(" + db.sql().JsonText("protocol_json", "trajectories.normalize") + ", 'none')",
       {ValueType::kText,
        "",
        "how the features were rescaled before learning",
        {"none", "zscore", "range"}}},
      {"created_at", "created_at", TimeDoc("when the study was first served")},
      {"participants", "(SELECT COUNT(*) FROM participants p WHERE p.study_id = studies.id)",
       IntegerDoc("its participants")},
      {"protocol_version", "protocol_version", IntegerDoc("its current protocol version")}};
  return Run(db, study_id, "study", "one row: the study", columns, "FROM studies WHERE id = ?");
}

StatusOr<Table> ExportProtocolVersions(Database& db, const std::string& study_id) {
  const auto count = [](const char* preview) {
    return std::string(
               "(SELECT COUNT(*) FROM participants p WHERE p.study_id = v.study_id AND "
               "p.protocol_version = v.version AND p.preview = ") +
           preview + ")";
  };
  const std::vector<Column> columns = {
      {"study", "v.study_id", TextDoc("the study's id")},
      {"protocol_version", "v.version", IntegerDoc("the version's number, from 1")},
      {"protocol_sha256", "v.protocol_sha256", TextDoc("the SHA-256 of its text")},
      {"created_at", "v.created_at", TimeDoc("when it was first served")},
      {"participants", count("0"), IntegerDoc("its participants, previews not counted")},
      {"previews", count("1"), IntegerDoc("its preview link's participants")},
      {"protocol", "v.protocol_json", JsonDoc("the protocol file's text")}};
  return Run(db, study_id, "protocol_versions", "one row per protocol version served", columns,
             "FROM protocol_versions v WHERE v.study_id = ? ORDER BY v.version");
}

namespace {

// The SQL of a step table's exported column (the table aliased t, its step s).
StatusOr<std::string> StepColumnSql(const SqlDialect& sql, const StepTable& table,
                                    const StepTableColumn& c) {
  const bool path =
      c.source == StepColumnSource::kPayloadText || c.source == StepColumnSource::kStoredJsonNumber;
  const bool plain_sql = c.sql.empty() || IsPlainSqlName(c.sql, /*dotted=*/path);
  const bool needs_sql = path || c.source == StepColumnSource::kJsonMemberName ||
                         c.source == StepColumnSource::kJoined;
  if (c.source == StepColumnSource::kJoined && !table.joined)
    return Status::InvalidArgument(table.name + "." + c.name, "a joined column without a join");
  if (!IsPlainSqlName(c.name) || !plain_sql || (needs_sql && c.sql.empty()))
    return Status::InvalidArgument(table.name + "." + c.name, "not a plain SQL name or path");
  switch (c.source) {
    case StepColumnSource::kStored:
      return "t." + (c.sql.empty() ? c.name : c.sql);
    case StepColumnSource::kUnexported:
      return Status::Internal("an unexported column is not exported");
    case StepColumnSource::kStepIndex:
      return std::string("s.step_index");
    case StepColumnSource::kPayloadText:
      return sql.JsonText("s.payload_json", c.sql);
    case StepColumnSource::kShownAt:
      return std::string("s.shown_at");
    case StepColumnSource::kAnsweredAt:
      return std::string("t.received_at");
    case StepColumnSource::kServerMs:
      return ServerMsSql(sql, "t");
    case StepColumnSource::kJsonMemberName:
      return "t." + c.sql;
    case StepColumnSource::kJsonMemberValue:
      return std::string("NULL");  // filled from the name column's object (ExpandJsonMembers)
    case StepColumnSource::kStoredJsonNumber: {
      const size_t dot = c.sql.find('.');
      if (dot == std::string::npos || c.sql.find('.', dot + 1) != std::string::npos)
        return Status::InvalidArgument(table.name + "." + c.name, "needs column.member");
      return sql.JsonNumber("t." + c.sql.substr(0, dot), c.sql.substr(dot + 1));
    }
    case StepColumnSource::kJoined:
      return "j." + c.sql;
  }
  return Status::Internal("unknown column source");
}

// A JSON value as a cell: integers and numbers as numbers, text as text, null as NULL, else its
// JSON text.
Cell CellOf(const nlohmann::json& value) {
  if (value.is_number_integer()) return value.get<std::int64_t>();
  if (value.is_number()) return value.get<double>();
  if (value.is_string()) return value.get<std::string>();
  if (value.is_null()) return std::monostate{};
  return value.dump();
}

// Each row one row per member of the JSON object in column `at` (StepColumnSource's
// kJsonMemberName): its name there, its value in the next column.
void ExpandJsonMembers(Table& table, size_t at) {
  std::vector<std::vector<Cell>> rows;
  for (auto& row : table.rows) {
    const auto* text = std::get_if<std::string>(&row[at]);
    const nlohmann::json object =
        text ? nlohmann::json::parse(*text, nullptr, false) : nlohmann::json();
    if (!object.is_object()) continue;
    for (const auto& [name, value] : object.items()) {
      std::vector<Cell> out = row;
      out[at] = name;
      out[at + 1] = CellOf(value);
      rows.push_back(std::move(out));
    }
  }
  table.rows = std::move(rows);
}

}  // namespace

StatusOr<Table> ExportStepTable(Database& db, const StepTable& table, const std::string& study_id) {
  if (!IsPlainSqlName(table.name))
    return Status::InvalidArgument(table.name, "not a plain SQL name");
  if (!table.rows_by.empty() && !IsPlainSqlName(table.rows_by))
    return Status::InvalidArgument(table.name + ".rows_by", "not a plain SQL name");
  std::vector<Column> columns =
      table.ids == ParticipantIds::kAll ? WithParticipantIds({kCompleted}) : WithShortIds({});
  const size_t ids = columns.size();  // before the table's columns
  std::vector<const StepTableColumn*> exported;
  for (const StepTableColumn& c : table.columns) {
    if (c.source == StepColumnSource::kUnexported) continue;
    auto sql = StepColumnSql(db.sql(), table, c);
    if (!sql.ok()) return sql.status();
    columns.push_back({c.name, std::move(sql).value(), c.doc});
    exported.push_back(&c);
  }
  columns.insert(columns.end(), {kPreview, kProtocolVersion});
  const std::string order = table.rows_by.empty() ? "" : ", t." + table.rows_by;
  std::string joined;
  if (table.joined) {
    if (!IsPlainSqlName(table.joined->name))
      return Status::InvalidArgument(table.joined->name, "not a plain SQL name");
    joined = " JOIN " + table.joined->name + " j ON j.step_id = t.step_id";
  }
  auto rows = Run(db, study_id, table.name, table.description, columns,
                  "FROM " + table.name + " t" + joined +
                      " JOIN steps s ON s.id = t.step_id JOIN participants p ON p.id = "
                      "s.participant_id WHERE p.study_id = ? ORDER BY p.id, s.step_index" +
                      order);
  if (!rows.ok()) return rows;
  for (size_t c = 0; c < exported.size(); ++c) {
    if (exported[c]->source != StepColumnSource::kJsonMemberName) continue;
    if (c + 1 == exported.size() || exported[c + 1]->source != StepColumnSource::kJsonMemberValue)
      return Status::InvalidArgument(table.name + "." + exported[c]->name,
                                     "a member's name column needs its value column next");
    ExpandJsonMembers(*rows, ids + c);
  }
  return rows;
}

std::vector<std::string> ExportTableNames(const StepKinds& kinds) {
  std::vector<std::string> order = {"participants", "client_events", "protocol_versions", "study"};
  std::vector<bool> placed(kinds.tables.size(), false);
  size_t first = 0;
  for (size_t k = 0; k < kinds.tables.size(); ++k) {
    if (!kinds.tables[k]->exported) {
      placed[k] = true;
    } else if (kinds.tables[k]->export_first) {
      order.insert(order.begin() + static_cast<std::ptrdiff_t>(first++), kinds.tables[k]->name);
      placed[k] = true;
    }
  }
  // Each after its export_after table (which may be another step table), else at the end.
  for (bool moved = true; moved;) {
    moved = false;
    for (size_t k = 0; k < kinds.tables.size(); ++k) {
      if (placed[k]) continue;
      const auto after = std::find(order.begin(), order.end(), kinds.tables[k]->export_after);
      if (after == order.end()) continue;
      order.insert(after + 1, kinds.tables[k]->name);
      placed[k] = moved = true;
    }
  }
  for (size_t k = 0; k < kinds.tables.size(); ++k)
    if (!placed[k]) order.push_back(kinds.tables[k]->name);
  return order;
}

StatusOr<std::vector<Table>> ExportAll(Database& db, const std::string& study_id,
                                       const StepKinds& kinds) {
  std::vector<Table> tables;
  using Export = std::function<StatusOr<Table>(Database&, const std::string&)>;
  const Export participants = [&](Database& from, const std::string& id) {
    return ExportParticipants(from, id, kinds);
  };
  const Export client_events = [&](Database& from, const std::string& id) {
    return ExportClientEvents(from, id, kinds);
  };
  for (const Export& export_table : std::initializer_list<Export>{
           participants, client_events, ExportProtocolVersions, ExportStudy}) {
    auto table = export_table(db, study_id);
    if (!table.ok()) return table.status();
    tables.push_back(std::move(table).value());
  }
  for (const StepTable* step_table : kinds.tables) {
    if (!step_table->exported) continue;
    auto table = ExportStepTable(db, *step_table, study_id);
    if (!table.ok()) return table.status();
    tables.push_back(std::move(table).value());
  }
  std::vector<Table> ordered;
  for (const std::string& name : ExportTableNames(kinds)) {
    const auto table = std::find_if(tables.begin(), tables.end(), [&](const Table& t) {
      return !t.name.empty() && t.name == name;
    });
    if (table == tables.end()) return Status::Error("the export has no table '" + name + "'");
    ordered.push_back(std::move(*table));
    table->name.clear();  // moved
  }
  for (const Table& table : tables)  // a table ExportTableNames does not list is a bug, not dropped
    if (!table.name.empty())
      return Status::Error("the export's table '" + table.name + "' is not in ExportTableNames");
  return ordered;
}

StatusOr<std::vector<std::string>> StudyIds(Database& db) {
  auto statement = db.Prepare("SELECT id FROM studies ORDER BY id");
  if (!statement.ok()) return statement.status();
  std::vector<std::string> ids;
  while (true) {
    auto row = statement->Step();
    if (!row.ok()) return row.status();
    if (!*row) return ids;
    ids.push_back(statement->ColumnText(0));
  }
}

}  // namespace scalestudy::store
