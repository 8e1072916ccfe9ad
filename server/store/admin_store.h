// The study's own row (open or closed, its counts) and what the experimenters and
// the servers share about access: the admin token's hash, login sessions, and the fingerprint of
// the secret participant links are made with. On one connection, inside the caller's
// Transaction where one is needed.
#ifndef SERVER_STORE_ADMIN_STORE_H_
#define SERVER_STORE_ADMIN_STORE_H_

#include <cstdint>
#include <optional>
#include <string>

#include "store/database.h"

namespace scalestudy::store {

struct StepKinds;  // step_table.h

// The study's participants (previews left out), completed ones and answers (the rows of the
// step kinds' tables that count as answers, StepTable::progress_answers), and its previews.
struct StudyCounts {
  std::int64_t participants = 0, completed = 0, answers = 0, previews = 0;
};

// A login session's account (migration 0012): none for the admin token's sessions.
struct AdminSessionOwner {
  std::optional<std::int64_t> account_id;
  std::string email, role;  // the account's ("" for the admin token)
  bool disabled = false;
};

class AdminStore {
 public:
  explicit AdminStore(Database& db) : db_(db) {}

  // The SHA-256 of the study's current protocol version (store/protocol_version_store.h);
  // nullopt for an unknown study.
  StatusOr<std::optional<std::string>> StoredProtocolSha256(const std::string& study_id);
  StatusOr<bool> IsOpen(const std::string& study_id);
  Status SetOpen(const std::string& study_id, bool open);
  StatusOr<StudyCounts> Counts(const std::string& study_id, const StepKinds& kinds);

  // The stored admin token's SHA-256 (hex), if one was generated.
  StatusOr<std::optional<std::string>> AdminTokenHash();
  Status InsertAdminToken(const std::string& sha256);
  // Admin login sessions by the SHA-256 of their id; times as UTC ISO 8601 text (utc_time.h).
  // `account_id`: whose login (nullopt: the admin token's).
  Status InsertAdminSession(const std::string& sha256, const std::string& created_at,
                            const std::string& expires_at,
                            std::optional<std::int64_t> account_id = std::nullopt);
  // Who a valid session (not revoked, expiring after `now`) belongs to; nullopt when invalid.
  StatusOr<std::optional<AdminSessionOwner>> AdminSessionOwnerOf(const std::string& sha256,
                                                                 const std::string& now);
  // Whether the session exists, is not revoked and expires after `now`.
  StatusOr<bool> AdminSessionValid(const std::string& sha256, const std::string& now);
  Status RevokeAdminSession(const std::string& sha256, const std::string& now);
  Status DeleteExpiredAdminSessions(const std::string& now);

  // The database's link-secret fingerprint: `fingerprint` is stored when there is none yet (the
  // first server to start), and the stored one is returned, whichever server stored it.
  StatusOr<std::string> SettleLinkSecretFingerprint(const std::string& fingerprint);

 private:
  Database& db_;
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_ADMIN_STORE_H_
