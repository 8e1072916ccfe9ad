// What the engine, its step types and the dashboard share about the one study a server runs:
// the protocol, the trajectory set, the learner, the database's connection pool, the log and the
// clock. Built once at start; read-only afterwards (the pool and the learner are thread-safe).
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
  // Migrates the database, stores the study (or checks it against the stored protocol), prepares
  // the learner and opens the pool.
  static base::StatusOr<std::unique_ptr<StudyContext>> Open(Protocol protocol,
                                                            learner::TrajectorySet set,
                                                            StudyContextOptions options);

  const Protocol& protocol() const { return protocol_; }
  const std::string& study_id() const { return protocol_.study_id; }
  const learner::TrajectorySet& set() const { return set_; }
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
  StudyContext(Protocol protocol, learner::TrajectorySet set, StudyContextOptions options)
      : protocol_(std::move(protocol)), set_(std::move(set)), options_(std::move(options)) {}

  Protocol protocol_;
  learner::TrajectorySet set_;
  StudyContextOptions options_;
  std::unique_ptr<StudyLearner> learner_;
  std::unique_ptr<store::ConnectionPool> pool_;
};

// `text` percent-encoded for a URL's path or query (unreserved characters kept).
std::string UrlEncode(std::string_view text);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STUDY_CONTEXT_H_
