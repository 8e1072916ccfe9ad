#include "study/admin_auth.h"

#include "store/admin_store.h"

namespace scalestudy::study {

AdminAuth::AdminAuth(Digest expected, std::unique_ptr<store::Database> db,
                     std::function<WallClock::time_point()> clock)
    : expected_(expected), clock_(std::move(clock)), db_(std::move(db)) {}

base::StatusOr<std::unique_ptr<AdminAuth>> AdminAuth::Open(
    const std::string& database, const std::optional<std::string>& environment_token,
    std::string* generated, std::function<WallClock::time_point()> clock) {
  auto db = store::Database::Open(database);
  if (!db.ok()) return db.status();
  auto make = [&](const Digest& expected) {
    return std::unique_ptr<AdminAuth>(new AdminAuth(expected, std::move(db).value(), clock));
  };
  if (environment_token) {
    if (environment_token->size() < 16)
      return base::Status::Error("SCALESTUDY_ADMIN_TOKEN must be at least 16 characters");
    return make(Sha256(*environment_token));
  }
  store::AdminStore store(**db);
  auto stored = store.AdminTokenHash();
  if (!stored.ok()) return stored.status();
  if (*stored) {
    Digest expected{};
    const std::string& hex = **stored;
    for (size_t i = 0; i < expected.size(); ++i)
      expected[i] = static_cast<std::uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
    return make(expected);
  }
  auto token = GenerateToken();
  if (!token.ok()) return token.status();
  if (auto s = store.InsertAdminToken(Sha256Hex(*token)); !s.ok()) return s;
  if (generated != nullptr) *generated = *token;
  return make(Sha256(*token));
}

bool AdminAuth::CheckToken(std::string_view presented) const {
  const Digest digest = Sha256(presented);
  std::uint8_t difference = 0;
  for (size_t i = 0; i < digest.size(); ++i) difference |= digest[i] ^ expected_[i];
  return difference == 0 && !presented.empty();
}

store::Database& AdminAuth::Connection() {
  if (db_->Broken()) db_->Reconnect();
  return *db_;
}

std::string AdminAuth::Now() const { return UtcTimestamp(clock_ ? clock_() : WallClock::now()); }

base::StatusOr<std::string> AdminAuth::StartSession() {
  auto id = GenerateToken();
  if (!id.ok()) return id.status();
  const WallClock::time_point now = clock_ ? clock_() : WallClock::now();
  std::lock_guard lock(mutex_);
  store::AdminStore store(Connection());
  if (auto s = store.DeleteExpiredAdminSessions(UtcTimestamp(now)); !s.ok()) return s;
  if (auto s = store.InsertAdminSession(Sha256Hex(*id), UtcTimestamp(now),
                                        UtcTimestamp(now + kSessionLifetime));
      !s.ok())
    return s;
  return id;
}

bool AdminAuth::CheckSession(std::string_view id) {
  if (id.empty()) return false;
  const std::string sha = Sha256Hex(id);  // hashed first: the lookup does not compare the id
  std::lock_guard lock(mutex_);
  auto valid = store::AdminStore(Connection()).AdminSessionValid(sha, Now());
  return valid.ok() && *valid;
}

base::Status AdminAuth::EndSession(std::string_view id) {
  const std::string sha = Sha256Hex(id);
  std::lock_guard lock(mutex_);
  return store::AdminStore(Connection()).RevokeAdminSession(sha, Now());
}

}  // namespace scalestudy::study
