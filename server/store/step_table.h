// A step kind's own table (StepType::table, study/steps/step_type.h): one row per answered step
// of the kind, keyed by step_id, with received_at set by the database; or several, numbered by
// one of its columns (rows_by: a quiz's attempts). The kind declares its columns, its export's
// columns (its own, the step's place, times and payload) and their codebook entries here; the
// store writes (InsertStepTableRow), reads back (LoadStepTableRows), exports (ExportStepTable,
// study_export.h) and copies (study_copy.h) the table from this description, and the kind's
// migration creates it:
//
//   CREATE TABLE <name> (step_id ... PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
//                        <columns>..., received_at ... DEFAULT <now>)
//
// or, with rows_by, `id INTEGER PRIMARY KEY, step_id ... NOT NULL REFERENCES ...` and
// UNIQUE (step_id, <rows_by>); a table written when its step is served has no received_at, and a
// table that joins it references it (answers' step_id references queries).
#ifndef SERVER_STORE_STEP_TABLE_H_
#define SERVER_STORE_STEP_TABLE_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "store/database.h"
#include "store/study_export.h"

namespace scalestudy::store {

// Where an exported column of a step table comes from.
enum class StepColumnSource {
  kStored,       // the table's own column (written by InsertStepTableRow)
  kUnexported,   // the table's own column, kept for the server (a request's hash), not exported
  kStepIndex,    // the step's place in the participant's plan
  kPayloadText,  // a text in the step's payload (what the page was given) at a dotted path
  kShownAt,      // when the server first served the step
  kAnsweredAt,   // when the server stored the row (its received_at)
  kServerMs,     // first served to stored, by the server's clock
  // A stored JSON object (its SQL column: `sql`) exported one row per member: this column is the
  // member's name, and the next one, kJsonMemberValue of the same column, its value (a number,
  // else the text). A row whose object is empty or not an object is left out.
  kJsonMemberName,
  kJsonMemberValue,
  // A number at a member of a stored JSON column, `sql` the column and the member, dotted
  // ("meta_json.reloads"); NULL when the member is missing.
  kStoredJsonNumber,
  // A stored column of the joined table (StepTable::joined), its SQL column `sql`.
  kJoined,
};

struct StepTableColumn {
  std::string name;  // the export's column: a plain SQL name (IsPlainSqlName)
  ColumnDoc doc;
  StepColumnSource source = StepColumnSource::kStored;
  // kStored: the SQL column, when it is not `name` ("meta_json" exported as "meta");
  // kUnexported: its SQL column is `name`;
  // kPayloadText: the dotted path ("rating.block.id"); kJsonMember*: the SQL column;
  // kStoredJsonNumber: the SQL column and the member, dotted; kJoined: the joined table's column.
  std::string sql = {};
};

// The export's usual step columns, with their codebook entries; `what` names the step ("the
// check") where the entry says what was served.
StepTableColumn StepIndexColumn();
StepTableColumn ShownAtColumn(const std::string& what = "the step");
StepTableColumn AnsweredAtColumn(const std::string& what = "the answer");
StepTableColumn ServerMsColumn();
// A block's steps: the stored block_position, and the block's id read from the payload at
// `path` ("rating.block.id").
StepTableColumn BlockPositionColumn();
StepTableColumn BlockIdColumn(const std::string& path);

// A column of the participants' export that counts a participant's rows of a step table: those
// whose stored integer column `where` is `equals` (an attention check passed), or all of them.
struct ParticipantCount {
  std::string name;         // the export's column: a plain SQL name
  std::string description;  // its codebook entry (an integer)
  std::string where = {};   // a kStored column; empty: every row
  std::int64_t equals = 0;
  // The participants' column it follows ("completed_at"); empty: the table's user_agent column.
  std::string after = {};
};

// Who an exported row of a step table belongs to: the short ids (participant, prolific_pid,
// condition, completed) or every id a recruiter gives (study, label, Prolific's and MTurk's
// ids), as the participants table has them, then completed.
enum class ParticipantIds { kShort, kAll };

// A family of columns of the participants' wide table (exporting::WideTable) that a step table's
// export rows fill: each row names its column from its `keys` cells (export columns) and gives
// it its `value` cell; a participant without such a row has an empty cell.
struct WideColumns {
  std::vector<std::string> keys;  // export columns of the table ("block", "query_index")
  std::string value;              // the export column the wide column holds ("response")
  // The wide column's name and codebook entry from a row's `keys` cells.
  std::string (*name)(const std::vector<Cell>& keys) = nullptr;
  ColumnDoc (*doc)(const std::vector<Cell>& keys) = nullptr;
  // The family's columns in the order of their keys' cells (a query index as a number); else
  // in the order of their names.
  bool ordered_by_keys = false;
};

// A protocol version of the study as the codebook is given it: its number and its parsed text.
struct ProtocolVersionText {
  std::string version;
  nlohmann::json protocol;
};

// A section of the codebook after its tables (export/codebook.h): a heading, a paragraph, a table
// (rows of plain texts, escaped when written) and a closing paragraph.
struct CodebookSection {
  std::string title, intro;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string outro = {};
};
// A kind's section of the codebook from the study's protocol versions (the survey fields'
// questions); none when it has nothing to say.
using CodebookSectionOf =
    std::optional<CodebookSection> (*)(const std::vector<ProtocolVersionText>&);

struct ParticipantResults;  // study_results.h: what the dashboard and the analysis read

// Files one stored row of a step table (its cells in StoredColumns' order) into its
// participant's results; an error (kInternal) for a row it cannot read.
using ResultsFiler = Status (*)(ParticipantResults& participant, const std::vector<Cell>& row);

struct StepTable {
  std::string name;         // the SQL table and the export's table: a plain SQL name
  std::string description;  // what one row is ("one row per answered practice question")
  // In export order, between the participant's ids and the preview flag and protocol version;
  // the kStored ones are the table's columns beside step_id and received_at, in that order.
  std::vector<StepTableColumn> columns;
  // The export table this one follows (store::ExportAll); empty: after the store's own tables.
  std::string export_after = {};
  // Several rows per step: the kStored column that numbers a step's rows (their order in the
  // export and in LoadStepTableRows); empty: one row per step.
  std::string rows_by = {};
  // The participants' export's counts of this table's rows, after its user_agent column.
  std::vector<ParticipantCount> participant_counts = {};
  // How LoadParticipantResults (study_results.h) files each row, a participant's in the order of
  // their steps (and rows_by), for the dashboard and the analysis; null: they read none of it.
  ResultsFiler file_results = nullptr;
  // Another table of the kind, with one row per step, that each row of this one belongs to (its
  // foreign key: an answer's query): exported with this one (kJoined columns), read with its
  // rows (ResultColumns), stored and copied before it. Null: none.
  const StepTable* joined = nullptr;
  // Whether the table has received_at (the answer's time); false for a row written when the step
  // is first served (the query shown), which has no answer's time.
  bool received_at = true;
  // Whether the table is exported on its own; false: only through a table that joins it.
  bool exported = true;
  // Exported first, before the store's tables (the answers); else after export_after.
  bool export_first = false;
  ParticipantIds ids = ParticipantIds::kShort;
  // The participants' wide table's columns this table's rows fill; empty: none.
  std::vector<WideColumns> wide = {};
  // Whether its rows are the study's answers in its progress (AdminStore::Counts, the
  // dashboard's and the API's "answers"): the answered queries.
  bool progress_answers = false;
  // Its section of the codebook after the tables; null: none.
  CodebookSectionOf codebook_section = nullptr;
};

// A column of the participants table that a kind writes (consent's version, answer and time:
// migration 0001), exported in the participants' table after the column `after` names.
struct ParticipantColumn {
  std::string name;    // the export's column: a plain SQL name
  std::string column;  // the participants table's column: a plain SQL name
  ColumnDoc doc;
  std::string after;  // a participants' export column ("current_step")
};

// What the store is told of the study layer's step kinds (study::StoredStepKinds()): their words
// (the codebook's values of a step's kind), their own tables, exported and copied with a study,
// the words of the kinds whose steps are a block's questions (a block's time runs from the
// first of them shown to the last answered), and the participants' columns they write.
struct StepKinds {
  std::vector<std::string> words;
  std::vector<const StepTable*> tables;
  std::vector<std::string> block_questions;
  std::vector<ParticipantColumn> participant_columns = {};
};

// Stores a row of step `step_id` in `table`: `cells` in the order of StoredColumns (NULL
// for monostate). kInvalidArgument when the count differs or a name is not plain SQL.
Status InsertStepTableRow(Database& db, const StepTable& table, std::int64_t step_id,
                          const std::vector<Cell>& cells);

// The rows of step `step_id` in `table`, in rows_by order: each its cells in the order of
// StoredColumns.
StatusOr<std::vector<std::vector<Cell>>> LoadStepTableRows(Database& db, const StepTable& table,
                                                           std::int64_t step_id);

// The SQL columns the table stores, in its kStored, kUnexported and kJsonMemberName columns'
// order (beside step_id and received_at).
std::vector<std::string> StoredColumns(const StepTable& table);
// StoredColumns as an SQL list, each after `prefix` ("t."), once the table's name, its columns
// and rows_by are plain SQL names (else kInvalidArgument naming the one that is not).
StatusOr<std::string> StoredColumnList(const StepTable& table, const std::string& prefix = "");

// The columns of a row of `table` as LoadParticipantResults and LoadParticipantStepRows read it:
// StoredColumns, then the joined table's StoredColumns, then the step's "shown_at" and the
// row's "received_at" (when the table has it). LoadStepTableRows' rows are StoredColumns only.
std::vector<std::string> ResultColumns(const StepTable& table);

// A participant's rows of `table`, in the order of their steps (and rows_by), each its cells in
// ResultColumns' order.
StatusOr<std::vector<std::vector<Cell>>> LoadParticipantStepRows(Database& db,
                                                                 const StepTable& table,
                                                                 std::int64_t participant_id);
// The SQL that reads ResultColumns: the select list and the tables (t the table, j the joined
// one, st the step), for LoadParticipantStepRows and LoadParticipantResults.
struct ResultRowsSql {
  std::string columns, from;
};
StatusOr<ResultRowsSql> ResultRowsSqlOf(const StepTable& table);

// The cell of column `column` (a ResultColumns name) in a row of `table` read back
// (LoadStepTableRows, LoadParticipantStepRows, ResultsFiler), as an integer or a text; null when
// the table reads no such column, the row is short or the cell holds another type.
const std::int64_t* IntegerCell(const StepTable& table, const std::vector<Cell>& row,
                                const std::string& column);
const std::string* TextCell(const StepTable& table, const std::vector<Cell>& row,
                            const std::string& column);
// The same cell as a number: an integer or a real one; none otherwise.
std::optional<double> NumberCell(const StepTable& table, const std::vector<Cell>& row,
                                 const std::string& column);

// Whether `name` may be spliced into SQL as a table or column name: [a-z_][a-z0-9_]* (with
// `dotted`, dots allowed too: a payload path), 1..63 characters.
bool IsPlainSqlName(const std::string& name, bool dotted = false);

}  // namespace scalestudy::store

#endif  // SERVER_STORE_STEP_TABLE_H_
