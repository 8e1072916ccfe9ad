// A study's protocol versions (migration 0014): each protocol text it was served with, its
// SHA-256, the fingerprint of its trajectory set and how many participants registered under it;
// the studies row names the current version (new participants register under it). Which change
// may become a version is the study layer's rule (study/protocol_versions.h), not the store's.
#ifndef SERVER_STORE_PROTOCOL_VERSION_STORE_H_
#define SERVER_STORE_PROTOCOL_VERSION_STORE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "store/database.h"

namespace scalestudy::store {

struct ProtocolVersionRow {
  int version = 1;
  std::string protocol_json, protocol_sha256, created_at;
  std::optional<std::string> trajectory_set_sha256;  // null: stored before versions existed
  std::int64_t participants = 0;                     // registered under it, previews included
  std::int64_t previews = 0;
};

// What a version is stored as.
struct ProtocolText {
  std::string json, sha256, trajectory_set_sha256;
};

class ProtocolVersionStore {
 public:
  explicit ProtocolVersionStore(Database& db) : db_(db) {}

  // Stores the study with `text` as its version 1 unless the study exists (servers starting
  // together: the first one's row stays).
  Status InsertStudy(const std::string& id, const std::string& title, const ProtocolText& text,
                     bool open);
  // Oldest first; empty for an unknown study.
  StatusOr<std::vector<ProtocolVersionRow>> Versions(const std::string& study_id);
  // The version new participants register under (the studies row's).
  StatusOr<int> CurrentVersion(const std::string& study_id);
  // Stores `version`; false when that number was taken (by another server starting at once).
  StatusOr<bool> InsertVersion(const std::string& study_id, int version, const ProtocolText& text);
  // Rewrites a version's text (one nobody registered under) or fills in its set's fingerprint.
  Status ReplaceVersion(const std::string& study_id, int version, const ProtocolText& text);
  // Makes `version` current: the studies row takes its text and `title`; `open` when set.
  Status MakeCurrent(const std::string& study_id, int version, const std::string& title,
                     std::optional<bool> open);

 private:
  Database& db_;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_PROTOCOL_VERSION_STORE_H_
