// A step kind's own table (StepType::table, study/steps/step_type.h): one row per answered step
// of the kind, keyed by step_id, with received_at set by the database. The kind declares its
// columns and their codebook entries here; the store writes (InsertStepTableRow), exports
// (ExportStepTable, study_export.h) and copies (study_copy.h) the table from this description,
// and the kind's migration creates it:
//
//   CREATE TABLE <name> (step_id ... PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
//                        <columns>..., received_at ... DEFAULT <now>)
#ifndef SERVER_STORE_STEP_TABLE_H_
#define SERVER_STORE_STEP_TABLE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "store/database.h"
#include "store/study_export.h"

namespace scalestudy::store {

struct StepTableColumn {
  std::string name;  // the SQL column and the export's column: [a-z_]+
  ColumnDoc doc;
};

struct StepTable {
  std::string name;         // the SQL table and the export's table: [a-z_]+
  std::string description;  // what one row is ("one row per answered practice question")
  std::vector<StepTableColumn> columns;  // beside step_id and received_at, in export order
};

// Stores the row of step `step_id` in `table`: `cells` in the order of its columns (NULL for
// monostate). kInvalidArgument when the count differs or a name is not [a-z_]+.
Status InsertStepTableRow(Database& db, const StepTable& table, std::int64_t step_id,
                          const std::vector<Cell>& cells);

// Whether `name` may be spliced into SQL as a table or column name: [a-z_]+, 1..63 characters.
bool IsPlainSqlName(const std::string& name);

}  // namespace scalestudy::store

#endif  // SERVER_STORE_STEP_TABLE_H_
