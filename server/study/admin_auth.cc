#include "study/admin_auth.h"

#include "store/study_store.h"

namespace scalestudy::study {

learner::StatusOr<AdminAuth> AdminAuth::Initialize(
    store::Database& db, const std::optional<std::string>& environment_token,
    std::string* generated) {
  if (environment_token) {
    if (environment_token->size() < 16)
      return learner::Status::Error("SCALESTUDY_ADMIN_TOKEN must be at least 16 characters");
    return AdminAuth(Sha256(*environment_token));
  }
  store::StudyStore store(db);
  auto stored = store.AdminTokenHash();
  if (!stored.ok()) return stored.status();
  if (*stored) {
    Digest expected{};
    const std::string& hex = **stored;
    for (size_t i = 0; i < expected.size(); ++i)
      expected[i] = static_cast<std::uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
    return AdminAuth(expected);
  }
  auto token = GenerateToken();
  if (!token.ok()) return token.status();
  if (auto s = store.InsertAdminToken(Sha256Hex(*token)); !s.ok()) return s;
  if (generated != nullptr) *generated = *token;
  return AdminAuth(Sha256(*token));
}

bool AdminAuth::Check(std::string_view presented) const {
  const Digest digest = Sha256(presented);
  std::uint8_t difference = 0;
  for (size_t i = 0; i < digest.size(); ++i) difference |= digest[i] ^ expected_[i];
  return difference == 0 && !presented.empty();
}

}  // namespace scalestudy::study
