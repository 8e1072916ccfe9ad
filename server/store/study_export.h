// One study's data as tables for experimenters (`scalestudy export`): one query per table, cells
// typed as SQLite stored them (NULL stays distinct from empty text). Every table holds only the
// rows of the participants of `study_id`: a database file may hold several studies (each served
// in turn, or by several servers), and an export of one must never carry another's. Reads only;
// safe while the server runs (WAL readers).
#ifndef SERVER_STORE_STUDY_EXPORT_H_
#define SERVER_STORE_STUDY_EXPORT_H_

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "store/database.h"

namespace scalestudy::store {

using Cell = std::variant<std::monostate, std::int64_t, double, std::string>;  // monostate: NULL
// The first `count` columns of `statement`'s current row (after Step() gave true).
std::vector<Cell> RowCells(const Statement& statement, int count);

// What a column of an exported table holds, for its codebook (export/codebook.h). The columns
// of every export are generated from these (study_export.cc), so the codebook cannot drift from
// the files.
enum class ValueType { kInteger, kNumber, kText, kBoolean, kTime, kJson };
std::string_view ToString(ValueType type);  // integer, number, text, boolean (0 / 1), time, json

struct ColumnDoc {
  ValueType type = ValueType::kText;
  std::string unit = {};                 // "ms", "s", ... ; empty: none
  std::string description = {};          // one sentence
  std::vector<std::string> levels = {};  // the allowed values, when they are a closed list
};

struct Table {
  std::string name;  // answers, participants, ratings, ..., client_events, study
  std::vector<std::string> columns;
  std::vector<std::vector<Cell>> rows;
  std::string description = {};      // what one row is
  std::vector<ColumnDoc> docs = {};  // per column, when documented (every export table is)
};

struct StepTable;  // step_table.h
struct StepKinds;  // step_table.h

// One row per participant: ids, status, completed flag, consent, times, block order, counts.
// Its block seconds are over the steps of `kinds`' block questions.
StatusOr<Table> ExportParticipants(Database& db, const std::string& study_id,
                                   const StepKinds& kinds);

// One row per event a page reported; the codebook lists `kinds`' words as its steps' kinds.
StatusOr<Table> ExportClientEvents(Database& db, const std::string& study_id,
                                   const StepKinds& kinds);

// One row: the study's id, title, the SHA-256 of its current protocol version, how its
// features were normalized before learning (the protocol's trajectories.normalize: zscore,
// range or none), when it was first served, and its participant count.
StatusOr<Table> ExportStudy(Database& db, const std::string& study_id);
// One row per protocol version (study/protocol_versions.h): its number, SHA-256, when it was
// stored, its participants and previews, and its text.
StatusOr<Table> ExportProtocolVersions(Database& db, const std::string& study_id);

// A step kind's own table (step_table.h): the participant's ids (short, or all of them), the
// kind's export columns (its own, its joined table's, the step's place, times and payload
// texts), the preview flag and the protocol version; in the participants' and their steps' order
// (and a step's rows in rows_by order). The answers (the query kind's, joined with its queries),
// the quiz attempts, the ratings, the surveys (the preference form's and post-survey's, one row
// per field) and the attention checks are such tables.
StatusOr<Table> ExportStepTable(Database& db, const StepTable& table, const std::string& study_id);

// The names of ExportAll's tables, in its order, without reading the database: the step kinds'
// tables exported first (`kinds.tables`, study::StoredStepKinds(): the answers), the store's
// tables below in that order, and the kinds' other exported tables each after its export_after
// table, else at the end in their order.
std::vector<std::string> ExportTableNames(const StepKinds& kinds);

// All of the above, in ExportTableNames' order.
StatusOr<std::vector<Table>> ExportAll(Database& db, const std::string& study_id,
                                       const StepKinds& kinds);

// The ids of the studies the database holds, in alphabetical order.
StatusOr<std::vector<std::string>> StudyIds(Database& db);

}  // namespace scalestudy::store

#endif  // SERVER_STORE_STUDY_EXPORT_H_
