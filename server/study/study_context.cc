#include "study/study_context.h"

#include "store/migrations.h"
#include "study/protocol_versions.h"
#include "study/steps/step_type.h"
#include "study/token.h"

namespace scalestudy::study {
namespace {

// The trajectory ids the protocol's blocks name are in `set` (study_files.h says the same with
// the features file and the set's ids, for check-protocol and serve).
base::Status CheckTrajectoriesOf(const Protocol& protocol, const learner::TrajectorySet& set) {
  const auto unknown = FindUnknownTrajectory(protocol, set);
  if (!unknown) return base::Status::Ok();
  return base::Status::InvalidArgument(
      unknown->field,
      "$." + unknown->field + ": trajectory '" + unknown->id + "' is not in the trajectory set");
}

}  // namespace

base::StatusOr<std::unique_ptr<StudyContext>> StudyContext::Open(Protocol protocol,
                                                                 learner::TrajectorySet set,
                                                                 StudyContextOptions options) {
  if (base::Status s = CheckTrajectoriesOf(protocol, set); !s.ok()) return s;
  std::string set_sha256 = TrajectorySetSha256(set);
  int version = 1;
  {
    auto db = store::Database::Open(options.database);
    if (!db.ok()) return db.status();
    if (auto migrated = store::Migrate(**db); !migrated.ok()) return migrated.status();
    auto settled = SettleProtocolVersion(**db, protocol, set_sha256);
    if (!settled.ok()) return settled.status();
    version = settled->version;
  }
  std::unique_ptr<StudyContext> context(new StudyContext(
      std::move(protocol), version, std::make_shared<const learner::TrajectorySet>(std::move(set)),
      std::move(set_sha256), std::move(options)));
  auto learner = StudyLearner::Create(context->protocol_, *context->set_);
  if (!learner.ok()) return learner.status();
  context->learner_ = std::move(learner).value();
  auto pool = store::ConnectionPool::Open(context->options_.database,
                                          context->options_.database_connections);
  if (!pool.ok()) return pool.status();
  context->pool_ = std::move(pool).value();
  return context;
}

base::StatusOr<std::unique_ptr<StudyContext>> StudyContext::ForVersion(
    const store::ProtocolVersionRow& version) const {
  if (version.trajectory_set_sha256 && *version.trajectory_set_sha256 != set_sha256_)
    return base::Status::Error("version " + std::to_string(version.version) + " of study '" +
                               study_id() + "' was served with another trajectory set");
  auto protocol = StoredVersionProtocol(study_id(), version, protocol_.source_dir);
  if (!protocol.ok()) return protocol.status();
  if (base::Status s = CheckTrajectoriesOf(*protocol, *set_); !s.ok()) return s;
  std::unique_ptr<StudyContext> context(
      new StudyContext(std::move(protocol).value(), version.version, set_, set_sha256_, options_));
  auto learner = StudyLearner::Create(context->protocol_, *context->set_);
  if (!learner.ok()) return learner.status();
  context->learner_ = std::move(learner).value();
  context->pool_ = pool_;
  return context;
}

void StudyContext::Log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

WallClock::time_point StudyContext::Now() const {
  return options_.clock ? options_.clock() : WallClock::now();
}

std::string StudyContext::MediaUrl(int trajectory, std::string_view extension) const {
  return "/media/" + UrlEncode(protocol_.study_id) + "/" + UrlEncode(set_->ids()[trajectory]) +
         std::string(extension);
}

nlohmann::json StudyContext::TrajectoryJson(int trajectory) const {
  nlohmann::json out = {{"id", set_->ids()[trajectory]},
                        {"video", MediaUrl(trajectory, ".mp4")},
                        {"poster", MediaUrl(trajectory, ".jpg")}};
  const auto& descriptions = protocol_.trajectories.descriptions;
  if (auto it = descriptions.find(set_->ids()[trajectory]); it != descriptions.end())
    out["description"] = it->second;
  return out;
}

std::string UrlEncode(std::string_view text) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : text) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

}  // namespace scalestudy::study
