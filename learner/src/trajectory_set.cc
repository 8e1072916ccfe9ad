#include "learner/trajectory_set.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_set>

namespace scalestudy::learner {
namespace {

std::string Location(std::string_view source, int line, int column) {
  std::ostringstream out;
  out << source << ":" << line;
  if (column > 0) out << ":" << column;
  out << ": ";
  return out.str();
}

// Splits one CSV record (RFC 4180 quoting, no embedded newlines) into trimmed fields.
base::StatusOr<std::vector<std::string>> SplitRecord(std::string_view line, std::string_view source,
                                                     int line_number) {
  std::vector<std::string> fields;
  std::string field;
  bool in_quotes = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_quotes) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        in_quotes = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      in_quotes = true;
    } else if (c == ',') {
      fields.push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  if (in_quotes) {
    return base::Status::Error(Location(source, line_number, 0) + "unterminated quoted field");
  }
  fields.push_back(field);
  for (auto& f : fields) {
    const auto begin = f.find_first_not_of(" \t");
    const auto end = f.find_last_not_of(" \t");
    f = begin == std::string::npos ? "" : f.substr(begin, end - begin + 1);
  }
  return fields;
}

}  // namespace

base::StatusOr<TrajectorySet> TrajectorySet::Create(Matrix features,
                                                    std::vector<std::string> feature_names,
                                                    std::vector<std::string> ids) {
  if (features.rows() < 2)
    return base::Status::Error("a trajectory set needs at least 2 trajectories");
  if (features.cols() < 1) return base::Status::Error("a trajectory set needs at least 1 feature");
  if (static_cast<size_t>(features.cols()) != feature_names.size()) {
    return base::Status::Error("feature_names has " + std::to_string(feature_names.size()) +
                               " names for " + std::to_string(features.cols()) + " features");
  }
  if (static_cast<size_t>(features.rows()) != ids.size()) {
    return base::Status::Error("ids has " + std::to_string(ids.size()) + " entries for " +
                               std::to_string(features.rows()) + " trajectories");
  }
  if (!features.allFinite()) return base::Status::Error("features must be finite");
  std::unordered_set<std::string> seen;
  for (const auto& id : ids) {
    if (!seen.insert(id).second) return base::Status::Error("duplicate trajectory id '" + id + "'");
  }
  return TrajectorySet(std::move(features), std::move(feature_names), std::move(ids));
}

int TrajectorySet::IndexOf(std::string_view id) const {
  for (size_t i = 0; i < ids_.size(); ++i) {
    if (ids_[i] == id) return static_cast<int>(i);
  }
  return -1;
}

double TrajectorySet::MaxRewardGap(const Vector& w) const {
  const Vector rewards = Rewards(w);
  return rewards.maxCoeff() - rewards.minCoeff();
}

int TrajectorySet::Optimal(const Vector& w) const {
  Eigen::Index best = 0;
  Rewards(w).maxCoeff(&best);
  return static_cast<int>(best);
}

namespace {

// A features CSV as it is read: the header's feature names, then each row's id and values.
struct CsvTable {
  std::vector<std::string> feature_names;
  std::vector<std::string> ids;
  std::vector<double> values;  // row-major
  std::unordered_set<std::string> seen_ids;
  bool has_header = false;
  bool has_id_column = false;
  int header_line = 0;
};

// The header row: an optional first column "id", then one named column per feature.
base::Status ReadHeader(const std::vector<std::string>& fields, std::string_view source,
                        int line_number, CsvTable& table) {
  table.has_header = true;
  table.header_line = line_number;
  table.has_id_column = !fields.empty() && fields[0] == "id";
  for (size_t c = table.has_id_column ? 1 : 0; c < fields.size(); ++c) {
    if (fields[c].empty())
      return base::Status::Error(Location(source, line_number, static_cast<int>(c) + 1) +
                                 "empty feature name in the header");
    table.feature_names.push_back(fields[c]);
  }
  if (table.feature_names.empty())
    return base::Status::Error(Location(source, line_number, 0) +
                               "the header names no feature columns");
  return base::Status::Ok();
}

// A data row: as many columns as the header, a new id (or the row's number), finite numbers.
base::Status ReadRow(const std::vector<std::string>& fields, std::string_view source,
                     int line_number, CsvTable& table) {
  const size_t first = table.has_id_column ? 1 : 0;
  const size_t expected = table.feature_names.size() + first;
  if (fields.size() != expected)
    return base::Status::Error(Location(source, line_number, 0) + "expected " +
                               std::to_string(expected) + " columns as in the header (line " +
                               std::to_string(table.header_line) + "), found " +
                               std::to_string(fields.size()));
  std::string id = table.has_id_column ? fields[0] : std::to_string(table.ids.size());
  if (table.has_id_column && id.empty())
    return base::Status::Error(Location(source, line_number, 1) + "empty trajectory id");
  if (!table.seen_ids.insert(id).second)
    return base::Status::Error(Location(source, line_number, 1) + "duplicate trajectory id '" + id +
                               "'");
  table.ids.push_back(std::move(id));
  for (size_t c = first; c < fields.size(); ++c) {
    const std::string& cell = fields[c];
    const int column = static_cast<int>(c) + 1;
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
    if (cell.empty() || ec != std::errc() || ptr != cell.data() + cell.size())
      return base::Status::Error(Location(source, line_number, column) + "'" + cell +
                                 "' is not a number (feature '" + table.feature_names[c - first] +
                                 "')");
    if (!std::isfinite(value))
      return base::Status::Error(Location(source, line_number, column) + "'" + cell +
                                 "' is not a finite number");
    table.values.push_back(value);
  }
  return base::Status::Ok();
}

}  // namespace

base::StatusOr<TrajectorySet> ParseTrajectorySetCsv(std::string_view text,
                                                    std::string_view source) {
  CsvTable table;
  int line_number = 0;
  int last_data_line = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_number == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    if (line.find_first_not_of(" \t") == std::string_view::npos) continue;
    last_data_line = line_number;
    auto fields = SplitRecord(line, source, line_number);
    if (!fields.ok()) return fields.status();
    const base::Status read = table.has_header ? ReadRow(*fields, source, line_number, table)
                                               : ReadHeader(*fields, source, line_number, table);
    if (!read.ok()) return read;
  }
  if (!table.has_header)
    return base::Status::Error(Location(source, 1, 0) + "empty file: no header row");
  if (table.ids.size() < 2)
    return base::Status::Error(Location(source, last_data_line, 0) + "found " +
                               std::to_string(table.ids.size()) +
                               " trajectories; a trajectory set needs at least 2");
  const int n = static_cast<int>(table.ids.size());
  const int d = static_cast<int>(table.feature_names.size());
  Matrix features = Eigen::Map<const Matrix>(table.values.data(), n, d);
  return TrajectorySet::Create(std::move(features), std::move(table.feature_names),
                               std::move(table.ids));
}

base::StatusOr<TrajectorySet> LoadTrajectorySetCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return base::Status::Error(path + ": cannot open the file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return ParseTrajectorySetCsv(buffer.str(), path);
}

}  // namespace scalestudy::learner
