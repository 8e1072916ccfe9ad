#include "study/admin_auth.h"

#include "store/account_store.h"
#include "store/admin_store.h"
#include "store/migrations.h"
#include "study/passwords.h"

namespace scalestudy::study {

std::string_view ToString(StudyRole role) {
  switch (role) {
    case StudyRole::kViewer:
      return "viewer";
    case StudyRole::kAnalyst:
      return "analyst";
    case StudyRole::kOwner:
      return "owner";
  }
  return "viewer";
}

std::optional<StudyRole> ParseStudyRole(std::string_view text) {
  for (StudyRole role : {StudyRole::kViewer, StudyRole::kAnalyst, StudyRole::kOwner})
    if (ToString(role) == text) return role;
  return std::nullopt;
}

AdminAuth::AdminAuth(Digest expected, std::unique_ptr<store::Database> db,
                     std::function<WallClock::time_point()> clock)
    : expected_(expected), clock_(std::move(clock)), db_(std::move(db)) {}

base::StatusOr<std::unique_ptr<AdminAuth>> AdminAuth::Open(
    const std::string& database, const std::optional<std::string>& environment_token,
    std::string* generated, std::function<WallClock::time_point()> clock) {
  auto db = store::Database::Open(database);
  if (!db.ok()) return db.status();
  if (auto migrated = store::Migrate(**db); !migrated.ok()) return migrated.status();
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
  // One that fails leaves it broken: its first statement answers Unavailable, the next call
  // retries.
  if (db_->Broken()) db_->Reconnect().IgnoreError();
  return *db_;
}

std::string AdminAuth::Now() const { return UtcTimestamp(clock_ ? clock_() : WallClock::now()); }

base::StatusOr<std::string> AdminAuth::StartSession(const AdminIdentity& who) {
  auto id = GenerateToken();
  if (!id.ok()) return id.status();
  const WallClock::time_point now = clock_ ? clock_() : WallClock::now();
  std::lock_guard lock(mutex_);
  store::AdminStore store(Connection());
  if (auto s = store.DeleteExpiredAdminSessions(UtcTimestamp(now)); !s.ok()) return s;
  if (auto s = store.InsertAdminSession(Sha256Hex(*id), UtcTimestamp(now),
                                        UtcTimestamp(now + kSessionLifetime), who.account_id);
      !s.ok())
    return s;
  return id;
}

std::optional<AdminIdentity> AdminAuth::Session(std::string_view id) {
  if (id.empty()) return std::nullopt;
  const std::string sha = Sha256Hex(id);  // hashed first: the lookup does not compare the id
  std::lock_guard lock(mutex_);
  auto owner = store::AdminStore(Connection()).AdminSessionOwnerOf(sha, Now());
  if (!owner.ok() || !owner->has_value() || (*owner)->disabled) return std::nullopt;
  const store::AdminSessionOwner& o = **owner;
  if (!o.account_id) return AdminIdentity{};
  return AdminIdentity{o.account_id, o.email, o.role == "superuser"};
}

base::StatusOr<std::optional<AdminIdentity>> AdminAuth::CheckPassword(const std::string& email,
                                                                      std::string_view password) {
  std::optional<store::AccountRow> account;
  {
    std::lock_guard lock(mutex_);
    auto found = store::AccountStore(Connection()).FindByEmail(email);
    if (!found.ok()) return found.status();
    account = *found;
  }
  // Hashed outside the lock (tens of milliseconds), and for an unknown email too.
  static const std::string kNoOnesHash = HashPassword("not anybody's password").value();
  const bool matches = VerifyPassword(
      account && account->password_hash ? *account->password_hash : kNoOnesHash, password);
  if (!matches || !account || !account->password_hash || account->disabled)
    return std::optional<AdminIdentity>();
  return std::optional<AdminIdentity>(
      AdminIdentity{account->id, account->email, account->role == "superuser"});
}

base::StatusOr<AdminIdentity> AdminAuth::CompleteSetup(std::string_view setup_token,
                                                       std::string_view password) {
  auto hash = HashPassword(password);
  if (!hash.ok()) return hash.status();
  std::lock_guard lock(mutex_);
  store::AccountStore accounts(Connection());
  auto account = accounts.FindBySetup(Sha256Hex(setup_token), Now());
  if (!account.ok()) return account.status();
  if (!account->has_value())
    return base::Status::NotFound(
        "token", "this setup link was used, has expired or is unknown; ask for a new one");
  if (auto s = accounts.SetPassword((*account)->id, *hash); !s.ok()) return s;
  return AdminIdentity{(*account)->id, (*account)->email, (*account)->role == "superuser"};
}

base::StatusOr<std::optional<StudyRole>> AdminAuth::RoleIn(const AdminIdentity& who,
                                                           const std::string& study_id) {
  if (who.superuser) return std::optional<StudyRole>(StudyRole::kOwner);
  std::lock_guard lock(mutex_);
  auto role = store::AccountStore(Connection()).MemberRole(study_id, *who.account_id);
  if (!role.ok()) return role.status();
  if (!role->has_value()) return std::optional<StudyRole>();
  return ParseStudyRole(**role);
}

base::Status AdminAuth::Audit(const std::string& actor, const std::string& action,
                              const std::optional<std::string>& study_id, const std::string& detail,
                              const std::string& address) {
  std::lock_guard lock(mutex_);
  return store::AccountStore(Connection()).InsertAudit(actor, action, study_id, detail, address);
}

base::Status AdminAuth::EndSession(std::string_view id) {
  const std::string sha = Sha256Hex(id);
  std::lock_guard lock(mutex_);
  return store::AdminStore(Connection()).RevokeAdminSession(sha, Now());
}

base::StatusOr<std::vector<store::AuditRow>> AdminAuth::AuditLog(
    const std::optional<std::string>& study_id) {
  std::lock_guard lock(mutex_);
  return store::AccountStore(Connection()).Audit(study_id);
}

}  // namespace scalestudy::study
