// Moving a study from one database to another (`scalestudy copy-db`), e.g. from the embedded
// SQLite file to the PostgreSQL server its replicas share: every row of the study, in one
// transaction on the target, from one consistent read of the source.
#ifndef SERVER_STORE_STUDY_COPY_H_
#define SERVER_STORE_STUDY_COPY_H_

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "store/database.h"

namespace scalestudy::store {

struct CopyReport {
  // How many rows each table received.
  std::map<std::string, std::int64_t> rows;
  // The source's participant ids and the target's (the target numbers rows its own way, after
  // any studies it holds already; the order is kept).
  std::map<std::int64_t, std::int64_t> participant_ids;
};

// Copies study `study_id` with all of its rows (participants, their block orders, steps,
// queries, answers, client events, posterior snapshots, the record of its deletions, and the
// step kinds' own tables (`kinds.tables`, study::StoredStepKinds(): quiz attempts, ratings,
// surveys, attention checks, practice answers) from `from` to `to`, which must be migrated to the
// same schema version. Refused (kConflict, field "study") when the target holds the study
// already, and when the two databases' participant links were made with different secrets (the
// link-secret fingerprints): a server holds one secret for all its studies. Nothing is written
// on failure. The admin token and sessions are the target's own and are not copied.
//
// Before it commits, the copy is checked: every export table of the study (study_export.h)
// read from the target equals the source's, cell by cell, participant ids mapped; a difference
// is an error naming the table, row and column, and nothing is written.
struct StepTable;  // step_table.h
struct StepKinds;  // step_table.h
StatusOr<CopyReport> CopyStudy(Database& from, Database& to, const std::string& study_id,
                               const StepKinds& kinds);

// The tables and columns CopyStudy copies with `step_tables` (for the test that compares them
// with the schema).
std::vector<std::pair<std::string, std::vector<std::string>>> CopiedColumns(
    std::span<const StepTable* const> step_tables);

}  // namespace scalestudy::store

#endif  // SERVER_STORE_STUDY_COPY_H_
