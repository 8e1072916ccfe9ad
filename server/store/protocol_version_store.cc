#include "store/protocol_version_store.h"

#include "store/query_rows.h"

namespace scalestudy::store {

Status ProtocolVersionStore::InsertStudy(const std::string& id, const std::string& title,
                                         const ProtocolText& text, bool open) {
  if (Status s = db_.Run("INSERT INTO studies (id, title, protocol_json, protocol_sha256, "
                         "is_open, protocol_version) VALUES (?, ?, ?, ?, ?, 1) "
                         "ON CONFLICT DO NOTHING",
                         id, title, text.json, text.sha256, open);
      !s.ok())
    return s;
  return db_.Run(
      "INSERT INTO protocol_versions (study_id, version, protocol_json, protocol_sha256, "
      "trajectory_set_sha256) VALUES (?, 1, ?, ?, ?) ON CONFLICT DO NOTHING",
      id, text.json, text.sha256, text.trajectory_set_sha256);
}

StatusOr<std::vector<ProtocolVersionRow>> ProtocolVersionStore::Versions(
    const std::string& study_id) {
  return QueryAll<ProtocolVersionRow>(
      db_.Query("SELECT v.version, v.protocol_json, v.protocol_sha256, v.created_at, "
                "v.trajectory_set_sha256, (SELECT COUNT(*) FROM participants p WHERE "
                "p.study_id = v.study_id AND p.protocol_version = v.version), (SELECT COUNT(*) "
                "FROM participants p WHERE p.study_id = v.study_id AND p.protocol_version = "
                "v.version AND p.preview = 1) FROM protocol_versions v WHERE v.study_id = ? "
                "ORDER BY v.version",
                study_id),
      [](const Statement& s) {
        ProtocolVersionRow row;
        row.version = static_cast<int>(s.ColumnInt(0));
        row.protocol_json = s.ColumnText(1);
        row.protocol_sha256 = s.ColumnText(2);
        row.created_at = s.ColumnText(3);
        row.trajectory_set_sha256 = OptionalText(s, 4);
        row.participants = s.ColumnInt(5);
        row.previews = s.ColumnInt(6);
        return row;
      });
}

StatusOr<int> ProtocolVersionStore::CurrentVersion(const std::string& study_id) {
  auto version = QueryInt(db_.Query("SELECT protocol_version FROM studies WHERE id = ?", study_id));
  if (!version.ok()) return version.status();
  return static_cast<int>(*version);
}

StatusOr<bool> ProtocolVersionStore::InsertVersion(const std::string& study_id, int version,
                                                   const ProtocolText& text) {
  auto insert = db_.Query(
      "INSERT INTO protocol_versions (study_id, version, protocol_json, protocol_sha256, "
      "trajectory_set_sha256) VALUES (?, ?, ?, ?, ?) ON CONFLICT DO NOTHING",
      study_id, version, text.json, text.sha256, text.trajectory_set_sha256);
  if (!insert.ok()) return insert.status();
  if (Status s = insert->Run(); !s.ok()) return s;
  return insert->Changes() == 1;
}

Status ProtocolVersionStore::ReplaceVersion(const std::string& study_id, int version,
                                            const ProtocolText& text) {
  return db_.Run(
      "UPDATE protocol_versions SET protocol_json = ?, protocol_sha256 = ?, "
      "trajectory_set_sha256 = ? WHERE study_id = ? AND version = ?",
      text.json, text.sha256, text.trajectory_set_sha256, study_id, version);
}

Status ProtocolVersionStore::MakeCurrent(const std::string& study_id, int version,
                                         const std::string& title, std::optional<bool> open) {
  return db_.Run(
      "UPDATE studies SET protocol_version = ?1, title = ?2, is_open = COALESCE(?3, is_open), "
      "protocol_json = (SELECT protocol_json FROM protocol_versions WHERE study_id = ?4 AND "
      "version = ?1), protocol_sha256 = (SELECT protocol_sha256 FROM protocol_versions WHERE "
      "study_id = ?4 AND version = ?1) WHERE id = ?4",
      version, title, open, study_id);
}

}  // namespace scalestudy::store
