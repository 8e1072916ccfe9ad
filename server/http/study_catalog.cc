#include "http/study_catalog.h"

#include <mutex>

namespace scalestudy::http {

void StudyCatalog::Put(std::shared_ptr<ServedStudy> study) {
  std::unique_lock lock(mutex_);
  const std::string id = study->id();
  studies_[id] = std::move(study);
}

bool StudyCatalog::Remove(std::string_view study_id) {
  std::unique_lock lock(mutex_);
  const auto found = studies_.find(study_id);
  if (found == studies_.end()) return false;
  studies_.erase(found);
  std::erase_if(token_study_, [&](const auto& entry) { return entry.second == study_id; });
  return true;
}

std::shared_ptr<ServedStudy> StudyCatalog::Find(std::string_view study_id) const {
  std::shared_lock lock(mutex_);
  const auto found = studies_.find(study_id);
  return found == studies_.end() ? nullptr : found->second;
}

std::vector<std::shared_ptr<ServedStudy>> StudyCatalog::All() const {
  std::shared_lock lock(mutex_);
  std::vector<std::shared_ptr<ServedStudy>> out;
  for (const auto& [id, study] : studies_) out.push_back(study);
  return out;
}

size_t StudyCatalog::size() const {
  std::shared_lock lock(mutex_);
  return studies_.size();
}

base::StatusOr<std::shared_ptr<ServedStudy>> StudyCatalog::ForToken(std::string_view token) {
  std::vector<std::shared_ptr<ServedStudy>> candidates;
  {
    std::shared_lock lock(mutex_);
    if (studies_.size() == 1) return studies_.begin()->second;
    if (const auto known = token_study_.find(std::string(token)); known != token_study_.end()) {
      if (const auto study = studies_.find(known->second); study != studies_.end())
        return study->second;
    }
    for (const auto& [id, study] : studies_) candidates.push_back(study);
  }
  // Asked outside the lock: each engine may read its database.
  for (const auto& study : candidates) {
    auto has = study->engine->HasParticipant(token);
    if (!has.ok()) return has.status();
    if (!*has) continue;
    std::unique_lock lock(mutex_);
    if (token_study_.size() >= kMaxRememberedTokens) token_study_.clear();
    token_study_[std::string(token)] = study->id();
    return study;
  }
  return std::shared_ptr<ServedStudy>();
}

}  // namespace scalestudy::http
