#include "study/study_context.h"

#include "store/admin_store.h"
#include "store/migrations.h"
#include "study/token.h"

namespace scalestudy::study {

base::StatusOr<std::unique_ptr<StudyContext>> StudyContext::Open(Protocol protocol,
                                                                 learner::TrajectorySet set,
                                                                 StudyContextOptions options) {
  {
    auto db = store::Database::Open(options.database);
    if (!db.ok()) return db.status();
    if (auto migrated = store::Migrate(**db); !migrated.ok()) return migrated.status();
    if (base::Status s = store::AdminStore(**db).EnsureStudy(
            protocol.study_id, protocol.title, protocol.source_text,
            Sha256Hex(protocol.source_text), protocol.open);
        !s.ok())
      return s;
  }
  std::unique_ptr<StudyContext> context(
      new StudyContext(std::move(protocol), std::move(set), std::move(options)));
  auto learner = StudyLearner::Create(context->protocol_, context->set_);
  if (!learner.ok()) return learner.status();
  context->learner_ = std::move(learner).value();
  auto pool = store::ConnectionPool::Open(context->options_.database,
                                          context->options_.database_connections);
  if (!pool.ok()) return pool.status();
  context->pool_ = std::move(pool).value();
  return context;
}

void StudyContext::Log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

WallClock::time_point StudyContext::Now() const {
  return options_.clock ? options_.clock() : WallClock::now();
}

std::string StudyContext::MediaUrl(int trajectory, std::string_view extension) const {
  return "/media/" + UrlEncode(protocol_.study_id) + "/" + UrlEncode(set_.ids()[trajectory]) +
         std::string(extension);
}

nlohmann::json StudyContext::TrajectoryJson(int trajectory) const {
  return {{"id", set_.ids()[trajectory]},
          {"video", MediaUrl(trajectory, ".mp4")},
          {"poster", MediaUrl(trajectory, ".jpg")}};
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
