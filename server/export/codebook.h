// The data dictionary of a study's export, written with every export (the CLI's files and the
// dashboard's downloads): codebook.md for people and dataset_description.json for machines, a
// schema.org Dataset in the Psych-DS style whose variableMeasured lists every column of every
// table. Both come from the tables' own column docs (store::Table::docs, from which the
// export's columns are generated), so they describe exactly the columns written.
#ifndef SERVER_EXPORT_CODEBOOK_H_
#define SERVER_EXPORT_CODEBOOK_H_

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "store/step_table.h"
#include "store/study_export.h"

namespace scalestudy::exporting {

// `file_of(table)` names a table's file (the CLI's "<study>_<date>_answers.csv"). After the
// tables, the sections of `kinds`' tables (StepTable::codebook_section) from the protocol_versions
// table's texts: the survey fields' questions and allowed answers.
std::string CodebookMarkdown(const std::vector<store::Table>& tables,
                             const std::function<std::string(const std::string&)>& file_of,
                             const store::StepKinds& kinds);

// {"@context": "https://schema.org/", "@type": "Dataset", "name", "description",
//  "variableMeasured": [{"@type": "PropertyValue", "propertyID": "<table>.<column>", "name",
//  "description", "unitText", "additionalType" (the value type), "levels"}]}.
nlohmann::json DatasetDescription(const std::vector<store::Table>& tables);

}  // namespace scalestudy::exporting

#endif  // SERVER_EXPORT_CODEBOOK_H_
