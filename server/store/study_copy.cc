#include "store/study_copy.h"

#include <optional>
#include <vector>

#include "store/query_rows.h"
#include "store/step_table.h"
#include "store/study_export.h"

namespace scalestudy::store {
namespace {

// Which id map a column's values go through on the way to the target.
enum class Remap { kNone, kParticipant, kStep };

struct CopiedColumn {
  const char* name;
  Remap remap = Remap::kNone;
};

// A table of the study: its columns but the one the target assigns (`generated_id`, whose old
// and new values fill `produces`), and which of the source's rows are the study's.
struct CopiedTable {
  const char* name;
  std::vector<CopiedColumn> columns;
  const char* generated_id;  // null: every column is copied as it is (or remapped)
  Remap produces;            // the map `generated_id` fills
  const char* study_rows;    // a WHERE clause with the study's id as ?1
};

constexpr char kOfStudyParticipants[] =
    "participant_id IN (SELECT id FROM participants WHERE study_id = ?1)";
constexpr char kOfStudySteps[] =
    "step_id IN (SELECT s.id FROM steps s JOIN participants p ON p.id = s.participant_id WHERE "
    "p.study_id = ?1)";

// The study's tables in the order their foreign keys need. A test compares these columns with
// the schema's, so that a migration that adds a column cannot be forgotten here.
const std::vector<CopiedTable>& StudyTables() {
  static const std::vector<CopiedTable> tables = {
      {"studies",
       {{"id"},
        {"title"},
        {"protocol_json"},
        {"protocol_sha256"},
        {"is_open"},
        {"created_at"},
        {"next_counterbalance_slot"},
        {"protocol_version"}},
       nullptr,
       Remap::kNone,
       "id = ?1"},
      {"protocol_versions",
       {{"study_id"},
        {"version"},
        {"protocol_json"},
        {"protocol_sha256"},
        {"trajectory_set_sha256"},
        {"created_at"}},
       nullptr,
       Remap::kNone,
       "study_id = ?1"},
      {"free_slots",
       {{"study_id"}, {"slot"}, {"reason"}, {"freed_at"}},
       nullptr,
       Remap::kNone,
       "study_id = ?1"},
      {"participants",
       {{"study_id"},
        {"token_sha256"},
        {"token_nonce"},
        {"label"},
        {"prolific_pid"},
        {"prolific_study_id"},
        {"prolific_session_id"},
        {"mturk_worker_id"},
        {"mturk_assignment_id"},
        {"user_agent"},
        {"seed"},
        {"counterbalance_slot"},
        {"status"},
        {"current_step"},
        {"consent_version"},
        {"consent_given"},
        {"consent_at"},
        {"created_at"},
        {"last_seen_at"},
        {"completed_at"},
        {"client_request_sha256"},
        {"condition_id"},
        {"revision"},
        {"preview"},
        {"protocol_version"}},
       "id",
       Remap::kParticipant,
       "study_id = ?1"},
      {"block_assignments",
       {{"participant_id", Remap::kParticipant}, {"position"}, {"block_index"}},
       nullptr,
       Remap::kNone,
       kOfStudyParticipants},
      {"steps",
       {{"participant_id", Remap::kParticipant},
        {"step_index"},
        {"public_id"},
        {"kind"},
        {"block_position"},
        {"payload_json"},
        {"shown_at"},
        {"answered_at"},
        {"request_sha256"},
        {"response_json"}},
       "id",
       Remap::kStep,
       kOfStudyParticipants},
      {"client_events",
       {{"participant_id", Remap::kParticipant},
        {"step_id", Remap::kStep},
        {"kind"},
        {"payload_json"},
        {"client_time_ms"},
        {"received_at"},
        {"tab"},
        {"seq"}},
       "id",
       Remap::kNone,
       kOfStudyParticipants},
      {"posterior_snapshots",
       {{"participant_id", Remap::kParticipant},
        {"block_position"},
        {"answer_count"},
        {"mean_w_json"},
        {"mean_alpha"},
        {"step_size"},
        {"samples_json"},
        {"created_at"},
        {"sd_w_json"},
        {"sd_alpha"},
        {"mean_sigma"},
        {"sd_sigma"}},
       nullptr,
       Remap::kNone,
       kOfStudyParticipants},
      {"deletions",
       {{"study_id"}, {"reason"}, {"deleted_at"}},
       "id",
       Remap::kNone,
       "study_id = ?1"},
  };
  return tables;
}

// Binds column `c` of `table` from the source row's column `column` to the insert's parameter
// `parameter`, a remapped id through `ids`.
Status BindCopied(const CopiedTable& table, size_t c, const Statement& source, int column,
                  Statement& target, int parameter,
                  std::map<Remap, std::map<std::int64_t, std::int64_t>>& ids) {
  switch (source.Type(column)) {
    case ColumnType::kNull:
      return target.BindNull(parameter);
    case ColumnType::kInteger: {
      std::int64_t value = source.ColumnInt(column);
      if (const Remap remap = table.columns[c].remap; remap != Remap::kNone) {
        const auto found = ids[remap].find(value);
        if (found == ids[remap].end())
          return Status::Error(std::string(table.name) + "." + table.columns[c].name + " " +
                               std::to_string(value) + " refers to a row outside the study");
        value = found->second;
      }
      return target.Bind(parameter, value);
    }
    case ColumnType::kReal:
      return target.Bind(parameter, source.ColumnDouble(column));
    case ColumnType::kText:
      return target.Bind(parameter, source.ColumnText(column));
  }
  return Status::Ok();
}

// Copies the study's rows of one table, filling `ids` (by Remap) as it goes.
Status CopyTable(Database& from, Database& to, const CopiedTable& table,
                 const std::string& study_id,
                 std::map<Remap, std::map<std::int64_t, std::int64_t>>& ids, std::int64_t& rows) {
  std::string select = "SELECT ", insert = "INSERT INTO " + std::string(table.name) + " (", values;
  if (table.generated_id) select += std::string(table.generated_id) + ", ";
  for (size_t c = 0; c < table.columns.size(); ++c) {
    select += (c ? ", " : "") + std::string(table.columns[c].name);
    insert += (c ? ", " : "") + std::string(table.columns[c].name);
    values += c ? ", ?" : "?";
  }
  select += " FROM " + std::string(table.name) + " WHERE " + table.study_rows;
  if (table.generated_id) select += " ORDER BY " + std::string(table.generated_id);
  insert += ") VALUES (" + values + ")";
  if (table.generated_id) insert += " RETURNING " + std::string(table.generated_id);

  auto source = from.Query(select, study_id);
  if (!source.ok()) return source.status();
  const int first = table.generated_id ? 1 : 0;
  while (true) {
    auto row = source->Step();
    if (!row.ok()) return row.status();
    if (!*row) return Status::Ok();
    auto target = to.Prepare(insert);
    if (!target.ok()) return target.status();
    for (size_t c = 0; c < table.columns.size(); ++c)
      if (Status bound = BindCopied(table, c, *source, first + static_cast<int>(c), *target,
                                    static_cast<int>(c) + 1, ids);
          !bound.ok())
        return bound;
    auto inserted = target->Step();
    if (!inserted.ok()) return inserted.status();
    if (table.generated_id && table.produces != Remap::kNone) {
      if (!*inserted) return Status::Error(std::string(table.name) + ": no id returned");
      ids[table.produces][source->ColumnInt(0)] = target->ColumnInt(0);
    }
    ++rows;
  }
}

// Whether `copy` (the target's export) equals `original` (the source's), participant ids mapped.
Status SameExports(const std::vector<Table>& original, const std::vector<Table>& copy,
                   const std::map<std::int64_t, std::int64_t>& participants) {
  if (original.size() != copy.size()) return Status::Error("the exports have different tables");
  for (size_t t = 0; t < original.size(); ++t) {
    const Table &a = original[t], &b = copy[t];
    if (a.columns != b.columns || a.rows.size() != b.rows.size())
      return Status::Error("the exports' " + a.name + " tables differ in shape (" +
                           std::to_string(a.rows.size()) + " rows, copied " +
                           std::to_string(b.rows.size()) + ")");
    for (size_t r = 0; r < a.rows.size(); ++r) {
      for (size_t c = 0; c < a.columns.size(); ++c) {
        Cell expected = a.rows[r][c];
        if (a.columns[c] == "participant" && std::holds_alternative<std::int64_t>(expected)) {
          const auto mapped = participants.find(std::get<std::int64_t>(expected));
          if (mapped != participants.end()) expected = mapped->second;
        }
        if (expected != b.rows[r][c])
          return Status::Error("the copy's " + a.name + " table differs at row " +
                               std::to_string(r + 1) + ", column " + a.columns[c]);
      }
    }
  }
  return Status::Ok();
}

StatusOr<std::optional<std::string>> Fingerprint(Database& db) {
  return QueryOne<std::string>(db.Query("SELECT fingerprint FROM link_secrets WHERE id = 1"),
                               [](const Statement& s) { return s.ColumnText(0); });
}

// A read of the source that stays consistent while its servers write (SQLite: one WAL snapshot;
// PostgreSQL: repeatable read).
class SnapshotRead {
 public:
  explicit SnapshotRead(Database& db) : db_(db) {
    status_ = db_.Exec(db_.dialect() == Dialect::kSqlite
                           ? "BEGIN"
                           : "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY");
  }
  ~SnapshotRead() {
    if (status_.ok()) db_.Exec("COMMIT").IgnoreError();  // a read-only snapshot: nothing to lose
  }
  const Status& status() const { return status_; }

 private:
  Database& db_;
  Status status_;
};

}  // namespace

namespace {

// The store's tables, then the step kinds' own (step_table.h: step_id, their columns,
// received_at when they have it, and their id when they have several rows per step), a joined
// table before the one that joins it (StoredStepKinds' order). The kinds' tables are
// static: the names outlive the copy.
std::vector<CopiedTable> TablesToCopy(std::span<const StepTable* const> step_tables) {
  std::vector<CopiedTable> tables = StudyTables();
  for (const StepTable* table : step_tables) {
    std::vector<CopiedColumn> columns = {{"step_id", Remap::kStep}};
    for (const StepTableColumn& column : table->columns) {
      if (column.source != StepColumnSource::kStored &&
          column.source != StepColumnSource::kUnexported &&
          column.source != StepColumnSource::kJsonMemberName)
        continue;
      columns.push_back({column.sql.empty() ? column.name.c_str() : column.sql.c_str()});
    }
    if (table->received_at) columns.push_back({"received_at"});
    // A table of several rows per step has its own ids (step_table.h), made anew in order.
    const char* id = table->rows_by.empty() ? nullptr : "id";
    tables.push_back({table->name.c_str(), std::move(columns), id, Remap::kNone, kOfStudySteps});
  }
  return tables;
}

}  // namespace

StatusOr<CopyReport> CopyStudy(Database& from, Database& to, const std::string& study_id,
                               const StepKinds& kinds) {
  const SnapshotRead snapshot(from);
  if (!snapshot.status().ok()) return snapshot.status();
  auto present = QueryInt(from.Query("SELECT COUNT(*) FROM studies WHERE id = ?", study_id));
  if (!present.ok()) return present.status();
  if (*present == 0)
    return Status::NotFound("study", from.name() + " has no study '" + study_id + "'");

  auto transaction = Transaction::Begin(to);
  if (!transaction.ok()) return transaction.status();
  auto already = QueryInt(to.Query("SELECT COUNT(*) FROM studies WHERE id = ?", study_id));
  if (!already.ok()) return already.status();
  if (*already > 0)
    return Status::Conflict(
        "study", to.name() + " already holds study '" + study_id + "'; nothing was copied");
  auto source_secret = Fingerprint(from);
  if (!source_secret.ok()) return source_secret.status();
  auto target_secret = Fingerprint(to);
  if (!target_secret.ok()) return target_secret.status();
  if (*source_secret && *target_secret && **source_secret != **target_secret)
    return Status::Conflict(
        "study",
        "the participant links of " + to.name() + " are made with another secret than those of " +
            from.name() +
            " (the link-secret fingerprints differ), and a server holds one secret: copy the "
            "study into a database of its own");
  if (*source_secret && !*target_secret) {
    if (Status s =
            to.Run("INSERT INTO link_secrets (id, fingerprint) VALUES (1, ?)", **source_secret);
        !s.ok())
      return s;
  }

  CopyReport report;
  std::map<Remap, std::map<std::int64_t, std::int64_t>> ids;
  for (const CopiedTable& table : TablesToCopy(kinds.tables)) {
    std::int64_t& rows = report.rows[table.name];
    if (Status s = CopyTable(from, to, table, study_id, ids, rows); !s.ok())
      return Status::Error("copying " + std::string(table.name) + ": " + s.message());
  }
  // The copy as experimenters will read it, before it is committed.
  auto original = ExportAll(from, study_id, kinds);
  if (!original.ok()) return original.status();
  auto copied = ExportAll(to, study_id, kinds);
  if (!copied.ok()) return copied.status();
  if (Status s = SameExports(*original, *copied, ids[Remap::kParticipant]); !s.ok())
    return Status::Error(s.message() + "; nothing was copied");
  if (Status s = (*transaction)->Commit(); !s.ok()) return s;
  report.participant_ids = std::move(ids[Remap::kParticipant]);
  return report;
}

std::vector<std::pair<std::string, std::vector<std::string>>> CopiedColumns(
    std::span<const StepTable* const> step_tables) {
  std::vector<std::pair<std::string, std::vector<std::string>>> out;
  for (const CopiedTable& table : TablesToCopy(step_tables)) {
    std::vector<std::string> columns;
    if (table.generated_id) columns.push_back(table.generated_id);
    for (const CopiedColumn& c : table.columns) columns.push_back(c.name);
    out.emplace_back(table.name, std::move(columns));
  }
  return out;
}

}  // namespace scalestudy::store
