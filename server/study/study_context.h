// What the engine, its step types and the dashboard share about one version of the study a
// server runs (study/protocol_versions.h): the version's protocol and learner, and, shared by
// every version of the study, the trajectory set, the database's connection pool, the log and
// the clock. Built once; read-only afterwards (the pool and the learner are thread-safe).
#ifndef SERVER_STUDY_STUDY_CONTEXT_H_
#define SERVER_STUDY_STUDY_CONTEXT_H_

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "base/status.h"
#include "learner/trajectory_set.h"
#include "store/connection_pool.h"
#include "store/protocol_version_store.h"
#include "study/protocol.h"
#include "study/study_learner.h"
#include "study/utc_time.h"

namespace scalestudy::study {

struct StudyContextOptions {
  std::string database;  // an SQLite file or a PostgreSQL URI; migrated before use
  int database_connections = 4;
  // The server's log for failures: what a client's 503 or 500 does not say (SQL, SQLite's and
  // the learner's messages). Called from request threads. Null: not logged.
  std::function<void(const std::string&)> log = nullptr;
  // The wall clock for the steps' shown times and the min_answer_ms check. Null: the system's.
  std::function<WallClock::time_point()> clock = nullptr;
};

class StudyContext {
 public:
  // Migrates the database, makes `protocol` the study's current version (SettleProtocolVersion:
  // refused when it would break the stored data), prepares the learner and opens the pool.
  static base::StatusOr<std::unique_ptr<StudyContext>> Open(Protocol protocol,
                                                            learner::TrajectorySet set,
                                                            StudyContextOptions options);
  // The context of another stored version of this study: its protocol and learner, this one's
  // set, pool, log and clock. The set must be the one the version was stored with.
  base::StatusOr<std::unique_ptr<StudyContext>> ForVersion(
      const store::ProtocolVersionRow& version) const;

  const Protocol& protocol() const { return protocol_; }
  const std::string& study_id() const { return protocol_.study_id; }
  // The protocol version this context serves (participants.protocol_version).
  int protocol_version() const { return protocol_version_; }
  const learner::TrajectorySet& set() const { return *set_; }
  const std::string& set_sha256() const { return set_sha256_; }
  const StudyLearner& learner() const { return *learner_; }
  store::ConnectionPool& pool() const { return *pool_; }

  // Writes `line` to the server's log (StudyContextOptions::log).
  void Log(const std::string& line) const;
  // StudyContextOptions::clock's time.
  WallClock::time_point Now() const;

  // The media URL of a trajectory's video (".mp4") or poster (".jpg"), and the {"id", "video",
  // "poster"} object the pages are given.
  std::string MediaUrl(int trajectory, std::string_view extension) const;
  nlohmann::json TrajectoryJson(int trajectory) const;

 private:
  StudyContext(Protocol protocol, int version, std::shared_ptr<const learner::TrajectorySet> set,
               std::string set_sha256, StudyContextOptions options)
      : protocol_(std::move(protocol)),
        protocol_version_(version),
        set_(std::move(set)),
        set_sha256_(std::move(set_sha256)),
        options_(std::move(options)) {}

  Protocol protocol_;
  int protocol_version_ = 1;
  std::shared_ptr<const learner::TrajectorySet> set_;
  std::string set_sha256_;  // TrajectorySetSha256
  StudyContextOptions options_;
  std::unique_ptr<StudyLearner> learner_;
  std::shared_ptr<store::ConnectionPool> pool_;
};

// The context of a stored protocol version of the study (the engine's, loaded on first use); an
// error when the version cannot be served (the database failed, or it no longer parses).
using VersionContexts = std::function<base::StatusOr<const StudyContext*>(int version)>;

// `text` percent-encoded for a URL's path or query (unreserved characters kept).
std::string UrlEncode(std::string_view text);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STUDY_CONTEXT_H_
