#include "study/protocol_versions.h"

#include <charconv>
#include <nlohmann/json.hpp>

#include "store/account_store.h"
#include "study/token.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;

// The shortest text that reads back as `value` (0.1, not 0.10000000000000001).
std::string Number(double value) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, value).ptr;
  return std::string(text, end);
}

std::string Position(size_t index) { return "position " + std::to_string(index + 1); }

// The first member in which two JSON values differ, as `"key": a vs b` (or the values).
std::string FirstDifference(const json& a, const json& b) {
  auto shown = [](const json* value) {
    std::string text = value ? value->dump() : "(absent)";
    return text.size() > 60 ? text.substr(0, 57) + "..." : text;
  };
  if (a.is_object() && b.is_object()) {
    json keys = a;
    keys.update(b);
    for (const auto& [key, unused] : keys.items()) {
      const json* in_a = a.contains(key) ? &a.at(key) : nullptr;
      const json* in_b = b.contains(key) ? &b.at(key) : nullptr;
      if (!in_a || !in_b || *in_a != *in_b)
        return "\"" + key + "\": " + shown(in_a) + " vs " + shown(in_b);
    }
  }
  return shown(&a) + " vs " + shown(&b);
}

std::string Participants(std::int64_t n) {
  return std::to_string(n) + (n == 1 ? " participant" : " participants");
}

// Why `protocol` cannot become current while `versions` (other than `except`) have participants.
base::Status CheckAgainstServed(const Protocol& protocol, const std::string& set_sha256,
                                const std::vector<store::ProtocolVersionRow>& versions,
                                int except) {
  for (const auto& served : versions) {
    if (served.version == except || served.participants == 0) continue;
    const std::string prefix = "study '" + protocol.study_id + "': the protocol cannot become " +
                               "a new version, because version " + std::to_string(served.version) +
                               " has " + Participants(served.participants) +
                               " whose stored answers ";
    const std::string advice = "; undo the change, or give the changed protocol a new study id";
    if (served.trajectory_set_sha256 && *served.trajectory_set_sha256 != set_sha256)
      return base::Status::Error(prefix +
                                 "name the trajectories of another set: the "
                                 "trajectory set (its ids, features or normalization) "
                                 "changed" +
                                 advice);
    auto old = StoredVersionProtocol(protocol.study_id, served, protocol.source_dir);
    if (!old.ok()) return old.status();
    if (auto reason = BreakingChange(*old, protocol))
      return base::Status::Error(prefix + "would not fit it: " + *reason + advice);
  }
  return base::Status::Ok();
}

}  // namespace

std::string TrajectorySetSha256(const learner::TrajectorySet& set) {
  std::string text;
  for (const auto& id : set.ids()) text += id + "\n";
  text += "\n";
  for (const auto& name : set.feature_names()) text += name + "\n";
  text += "\n";
  for (int i = 0; i < set.size(); ++i) {
    for (int j = 0; j < set.dimension(); ++j) text += Number(set.features()(i, j)) + " ";
    text += "\n";
  }
  return Sha256Hex(text);
}

std::optional<std::string> BreakingChange(const Protocol& served, const Protocol& changed) {
  for (size_t i = 0; i < served.blocks.size(); ++i) {
    const Block& was = served.blocks[i];
    const std::string name = "block '" + was.id + "'";
    if (i >= changed.blocks.size() || changed.blocks[i].id != was.id) {
      for (size_t j = 0; j < changed.blocks.size(); ++j)
        if (changed.blocks[j].id == was.id)
          return name + " moved from " + Position(i) + " to " + Position(j) +
                 " (stored block orders name blocks by position; add new blocks after the "
                 "existing ones)";
      return name + " (" + Position(i) + ") was removed";
    }
    const Block& is = changed.blocks[i];
    if (is.role != was.role)
      return name + " changed its role from " + std::string(ToString(was.role)) + " to " +
             std::string(ToString(is.role));
    if (is.feedback.kind != was.feedback.kind)
      return name + " changed its feedback type from " + std::string(ToString(was.feedback.kind)) +
             " to " + std::string(ToString(is.feedback.kind));
    if (is.feedback.epsilon != was.feedback.epsilon)
      return name + " changed its feedback's epsilon from " + Number(was.feedback.epsilon) +
             " to " + Number(is.feedback.epsilon) + " (stored levels are on the old grid)";
  }
  for (const Condition& was : served.conditions) {
    bool kept = false;
    for (const Condition& is : changed.conditions) kept = kept || is.id == was.id;
    if (!kept) return "condition '" + was.id + "' was removed";
  }
  return std::nullopt;
}

std::optional<std::string> LearningDifference(const Protocol& a, const Protocol& b) {
  const json root_a = json::parse(a.source_text, nullptr, false);
  const json root_b = json::parse(b.source_text, nullptr, false);
  auto member = [](const json& root, const char* key) {
    return root.is_object() && root.contains(key) ? root.at(key) : json();
  };
  if (member(root_a, "model") != member(root_b, "model"))
    return "the model (" + FirstDifference(member(root_a, "model"), member(root_b, "model")) + ")";
  const json blocks_a = member(root_a, "blocks"), blocks_b = member(root_b, "blocks");
  const size_t n = std::max(a.blocks.size(), b.blocks.size());
  for (size_t i = 0; i < n; ++i) {
    if (i >= a.blocks.size() || i >= b.blocks.size())
      return "block '" + (i < a.blocks.size() ? a.blocks[i] : b.blocks[i]).id + "' (" +
             Position(i) + ") is in only one of them";
    if (blocks_a.at(i) != blocks_b.at(i))
      return "block '" + a.blocks[i].id + "' (" + FirstDifference(blocks_a.at(i), blocks_b.at(i)) +
             ")";
  }
  return std::nullopt;
}

base::StatusOr<Protocol> StoredVersionProtocol(const std::string& study_id,
                                               const store::ProtocolVersionRow& row,
                                               const std::string& source_dir) {
  auto protocol = ParseProtocol(
      row.protocol_json,
      "version " + std::to_string(row.version) + " of study '" + study_id + "' (as stored)",
      source_dir.empty() ? "." : source_dir);
  if (!protocol.ok()) return protocol.status();
  if (protocol->study_id != study_id)
    return base::Status::Error("version " + std::to_string(row.version) + " of study '" + study_id +
                               "' is stored with the study id '" + protocol->study_id + "'");
  return protocol;
}

namespace {

// The study's versions as stored: the one with this text (if any), the current one, the highest
// number, and how many participants there are in all.
struct StoredVersions {
  const store::ProtocolVersionRow* same = nullptr;
  const store::ProtocolVersionRow* current = nullptr;
  int last = 0;
  std::int64_t participants = 0;
};

StoredVersions SurveyVersions(const std::vector<store::ProtocolVersionRow>& versions,
                              const std::string& sha256, int current) {
  StoredVersions out;
  for (const auto& v : versions) {
    out.participants += v.participants;
    if (v.protocol_sha256 == sha256) out.same = &v;
    if (v.version == current) out.current = &v;
    out.last = std::max(out.last, v.version);
  }
  return out;
}

// Which version the text is, storing it when it is new: the same text as a stored version is
// that version again; a changed text replaces the current version when no one registered under
// it, else it is the next version.
base::StatusOr<SettledVersion> StoreVersion(store::ProtocolVersionStore& store,
                                            const Protocol& protocol,
                                            const store::ProtocolText& text,
                                            const std::vector<store::ProtocolVersionRow>& versions,
                                            const StoredVersions& stored, int current) {
  SettledVersion settled;
  const std::string& study = protocol.study_id;
  if (stored.same) {
    settled.version = stored.same->version;
    settled.change =
        stored.same->version == current ? VersionChange::kSame : VersionChange::kBackToEarlier;
    if (base::Status s =
            CheckAgainstServed(protocol, text.trajectory_set_sha256, versions, settled.version);
        !s.ok())
      return s;
    if (!stored.same->trajectory_set_sha256)  // stored before versions: its set is this one
      if (base::Status s = store.ReplaceVersion(study, settled.version, text); !s.ok()) return s;
    return settled;
  }
  if (stored.current->participants == 0) {
    settled.version = current;
    settled.change = VersionChange::kStored;
    if (base::Status s =
            CheckAgainstServed(protocol, text.trajectory_set_sha256, versions, current);
        !s.ok())
      return s;
    if (base::Status s = store.ReplaceVersion(study, current, text); !s.ok()) return s;
    return settled;
  }
  settled.version = stored.last + 1;
  settled.change = VersionChange::kNewVersion;
  if (base::Status s = CheckAgainstServed(protocol, text.trajectory_set_sha256, versions, 0);
      !s.ok())
    return s;
  auto inserted = store.InsertVersion(study, settled.version, text);
  if (!inserted.ok()) return inserted.status();
  if (!*inserted)
    return base::Status::Error("study '" + study + "': another server stored version " +
                               std::to_string(settled.version) +
                               " at the same time; start this one again");
  return settled;
}

// The audit log's line for a version that changed (none for the same text again).
base::Status AuditVersionChange(store::Database& db, const std::string& study_id,
                                const SettledVersion& settled, const std::string& sha256) {
  if (settled.change == VersionChange::kSame) return base::Status::Ok();
  static constexpr const char* kWhat[] = {"", "replaced (no one had registered under it)", "new",
                                          "an earlier text, current again"};
  return store::AccountStore(db).InsertAudit("server", "protocol_version", study_id,
                                             "version " + std::to_string(settled.version) + ", " +
                                                 kWhat[static_cast<int>(settled.change)] +
                                                 ", sha256 " + sha256,
                                             "");
}

}  // namespace

base::StatusOr<SettledVersion> SettleProtocolVersion(store::Database& db, const Protocol& protocol,
                                                     const std::string& set_sha256) {
  const store::ProtocolText text{protocol.source_text, Sha256Hex(protocol.source_text), set_sha256};
  store::ProtocolVersionStore store(db);
  auto transaction = store::Transaction::Begin(db);
  if (!transaction.ok()) return transaction.status();
  if (base::Status s = store.InsertStudy(protocol.study_id, protocol.title, text, protocol.open);
      !s.ok())
    return s;
  auto versions = store.Versions(protocol.study_id);
  if (!versions.ok()) return versions.status();
  auto current = store.CurrentVersion(protocol.study_id);
  if (!current.ok()) return current.status();
  const StoredVersions stored = SurveyVersions(*versions, text.sha256, *current);
  if (!stored.current)
    return base::Status::Error("study '" + protocol.study_id + "' has no stored protocol version " +
                               std::to_string(*current));
  auto settled = StoreVersion(store, protocol, text, *versions, stored, *current);
  if (!settled.ok()) return settled.status();
  // The open state is the experimenters' (the dashboard's) but for a changed file of a study
  // no one has registered for yet.
  const bool file_decides = settled->change == VersionChange::kStored && stored.participants == 0;
  if (base::Status s =
          store.MakeCurrent(protocol.study_id, settled->version, protocol.title,
                            file_decides ? std::optional<bool>(protocol.open) : std::nullopt);
      !s.ok())
    return s;
  if (base::Status s = AuditVersionChange(db, protocol.study_id, *settled, text.sha256); !s.ok())
    return s;
  if (base::Status s = (*transaction)->Commit(); !s.ok()) return s;
  return settled;
}

}  // namespace scalestudy::study
