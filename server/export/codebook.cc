#include "export/codebook.h"

#include <sstream>

#include "export/table_formats.h"
#include "store/step_table.h"

namespace scalestudy::exporting {
namespace {

using nlohmann::json;

const store::Table* Find(const std::vector<store::Table>& tables, const std::string& name) {
  for (const auto& t : tables)
    if (t.name == name) return &t;
  return nullptr;
}

// The cell as text ("" when missing).
std::string TextCell(const store::Table& table, size_t row, const std::string& column) {
  for (size_t c = 0; c < table.columns.size(); ++c)
    if (table.columns[c] == column && row < table.rows.size()) return CellText(table.rows[row][c]);
  return "";
}

// A markdown table cell: no line breaks or pipes.
std::string Cell(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  std::string out;
  for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string Levels(const std::vector<std::string>& levels) {
  std::string out;
  for (const auto& l : levels) out += (out.empty() ? "" : ", ") + l;
  return out;
}

// The protocol versions' texts, from the protocol_versions table (none without it).
std::vector<store::ProtocolVersionText> ProtocolTexts(const std::vector<store::Table>& tables) {
  std::vector<store::ProtocolVersionText> texts;
  const store::Table* versions = Find(tables, "protocol_versions");
  if (!versions) return texts;
  for (size_t r = 0; r < versions->rows.size(); ++r) {
    json protocol = json::parse(TextCell(*versions, r, "protocol"), nullptr, false);
    if (protocol.is_object())
      texts.push_back({TextCell(*versions, r, "protocol_version"), std::move(protocol)});
  }
  return texts;
}

void WriteSection(const store::CodebookSection& section, std::ostringstream& md) {
  md << "## " << section.title << "\n\n" << section.intro << "\n\n|";
  for (const std::string& column : section.header) md << " " << Cell(column) << " |";
  md << "\n|";
  for (size_t c = 0; c < section.header.size(); ++c) md << "---|";
  md << "\n";
  for (const auto& row : section.rows) {
    md << "|";
    for (const std::string& cell : row) md << " " << Cell(cell) << " |";
    md << "\n";
  }
  md << "\n";
  if (!section.outro.empty()) md << section.outro << "\n\n";
}

}  // namespace

std::string CodebookMarkdown(const std::vector<store::Table>& tables,
                             const std::function<std::string(const std::string&)>& file_of,
                             const store::StepKinds& kinds) {
  std::ostringstream md;
  const store::Table* study = Find(tables, "study");
  const std::string id = study ? TextCell(*study, 0, "study") : "";
  md << "# Codebook: " << (study ? TextCell(*study, 0, "title") : "") << " (" << id << ")\n\n"
     << "Every file of this export, every column, in order. Empty cells are missing values "
        "(NULL). Times are UTC ISO 8601 with milliseconds. Booleans are 0 / 1. The same "
        "dictionary, machine-readable: the export's `dataset_description.json`.\n\n";
  for (const store::Table& table : tables) {
    md << "## " << file_of(table.name) << "\n\n"
       << table.description << ".\n\n"
       << "| column | type | unit | allowed values | description |\n|---|---|---|---|---|\n";
    for (size_t c = 0; c < table.columns.size(); ++c) {
      const store::ColumnDoc doc = c < table.docs.size() ? table.docs[c] : store::ColumnDoc{};
      md << "| " << table.columns[c] << " | " << store::ToString(doc.type) << " | "
         << Cell(doc.unit) << " | " << Cell(Levels(doc.levels)) << " | " << Cell(doc.description)
         << " |\n";
    }
    md << "\n";
  }
  const std::vector<store::ProtocolVersionText> texts = ProtocolTexts(tables);
  for (const store::StepTable* table : kinds.tables)
    if (table->codebook_section)
      if (const auto section = table->codebook_section(texts)) WriteSection(*section, md);
  return md.str();
}

json DatasetDescription(const std::vector<store::Table>& tables) {
  const store::Table* study = Find(tables, "study");
  json variables = json::array();
  for (const store::Table& table : tables) {
    for (size_t c = 0; c < table.columns.size(); ++c) {
      const store::ColumnDoc doc = c < table.docs.size() ? table.docs[c] : store::ColumnDoc{};
      json v = {{"@type", "PropertyValue"},
                {"propertyID", table.name + "." + table.columns[c]},
                {"name", table.columns[c]},
                {"description", table.name + ": " + doc.description},
                {"additionalType", std::string(store::ToString(doc.type))}};
      if (!doc.unit.empty()) v["unitText"] = doc.unit;
      if (!doc.levels.empty()) v["levels"] = doc.levels;
      variables.push_back(std::move(v));
    }
  }
  const std::string id = study ? TextCell(*study, 0, "study") : "";
  return {{"@context", "https://schema.org/"},
          {"@type", "Dataset"},
          {"name", study ? TextCell(*study, 0, "title") : id},
          {"description",
           "The data of study '" + id +
               "' exported by scalestudy: robot trajectory comparisons answered by scale "
               "feedback or soft choice, with the learned posteriors (Wilde et al. 2021). "
               "codebook.md describes every file."},
          {"identifier", id},
          {"variableMeasured", variables}};
}

}  // namespace scalestudy::exporting
