// Export tables as files: RFC 4180 CSV (optionally with a UTF-8 byte-order mark for Excel), the
// wide one-row-per-participant table, and JSON.
#ifndef SERVER_EXPORT_TABLE_FORMATS_H_
#define SERVER_EXPORT_TABLE_FORMATS_H_

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "store/step_table.h"
#include "store/study_export.h"

namespace scalestudy::exporting {

// A cell as CSV text: NULL is empty, numbers in shortest round-trip form, text as is.
std::string CellText(const store::Cell& cell);

// A text cell as it may go into a CSV file opened by a spreadsheet: text beginning with '=', '+',
// '-', '@', a tab or a carriage return gets a leading "'" (OWASP's advice against formula
// injection), so Excel and LibreOffice show it instead of evaluating it. Other text is unchanged.
std::string NeutralisedText(const std::string& text);

// RFC 4180: a header row, CRLF line ends, fields with a comma, quote, CR or LF quoted and their
// quotes doubled. Text cells are neutralised (NeutralisedText); numbers never are (-0.3 stays a
// number).
void WriteCsv(const store::Table& table, std::ostream& out, bool byte_order_mark);

// One row per participant: the participants table's columns, then the columns the step kinds'
// tables fill (store::WideColumns), each family in its table's place in `sources` (the
// export's order): per block id and query index "<block>_q<k>" (the response), per learning
// block "<block>_rating", per field of the (long) surveys table "<kind>_<field>" (form_<field>,
// survey_<field>: its value). Keyed by block id, so the columns mean the same whatever order a
// participant saw the blocks in; each column documented (Table::docs) for the codebook.
store::Table WideTable(
    const store::Table& participants,
    const std::vector<std::pair<const store::Table*, const store::WideColumns*>>& sources);

// Inserts WideTable after the "participants" table of `tables` (store::ExportAll's list), from
// the tables of `kinds` there that fill wide columns; does nothing without the participants or
// such a table.
void InsertWideTable(std::vector<store::Table>& tables, const store::StepKinds& kinds);
// The same for the tables' names (store::ExportTableNames): the files an export writes.
void InsertWideTableName(std::vector<std::string>& names, const store::StepKinds& kinds);

// {"<table>": [{"<column>": value, ...}, ...], ...}; JSON text columns (meta, response, payload,
// posterior_mean_w) are embedded as JSON.
nlohmann::json TablesJson(const std::vector<store::Table>& tables);

}  // namespace scalestudy::exporting

#endif  // SERVER_EXPORT_TABLE_FORMATS_H_
