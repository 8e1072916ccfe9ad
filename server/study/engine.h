// The study engine: participants, their step plans and their learning, behind the JSON API's
// operations (docs/api.md). HTTP-independent: each operation takes the request's parts and
// returns a status code and a JSON body, so the HTTP layer is a thin router.
//
// Concurrency: work for one participant is serialised by that participant's lock; different
// participants run in parallel. Learning (posterior update, query selection) happens under the
// participant's lock only, outside any database transaction; each request then writes its rows
// in one transaction, committed before the response exists.
#ifndef SERVER_STUDY_ENGINE_H_
#define SERVER_STUDY_ENGINE_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "learner/trajectory_set.h"
#include "store/connection_pool.h"
#include "store/study_export.h"
#include "study/fifo_gate.h"
#include "study/protocol.h"
#include "study/study_learner.h"
#include "study/utc_time.h"

namespace scalestudy::study {

struct ApiResponse {
  int status = 200;
  nlohmann::json body;
};

struct EngineOptions {
  std::string database_path;  // migrated before use
  std::string secret_key;     // participant tokens are HMAC(key, nonce); see token.h
  int database_connections = 4;
  // How many learning computations run at once (0: one per core); the rest queue in arrival
  // order (fifo_gate.h).
  int learning_slots = 0;
  // The server's log for failures: what a client's 503 or 500 does not say (SQL, SQLite's and
  // the learner's messages). Called from request threads. Null: not logged.
  std::function<void(const std::string&)> log = nullptr;
  // The wall clock for the steps' shown times and the min_answer_ms check. Null: the system's.
  std::function<WallClock::time_point()> clock = nullptr;
  // Replaces the protocol's seed (`serve --seed`); see Protocol::seed.
  std::optional<std::uint64_t> seed = std::nullopt;
};

class StudyEngine {
 public:
  // Loads the study into the database (migrating it), checks the protocol against what is
  // stored, and prepares the learner.
  static base::StatusOr<std::unique_ptr<StudyEngine>> Create(Protocol protocol,
                                                             learner::TrajectorySet set,
                                                             EngineOptions options);
  ~StudyEngine();

  const Protocol& protocol() const { return protocol_; }
  const learner::TrajectorySet& set() const { return set_; }
  const StudyLearner& learner() const { return *learner_; }
  const std::string& database_path() const { return options_.database_path; }

  // POST /api/studies/{study}/participants
  ApiResponse CreateParticipant(std::string_view study_id, std::string_view body,
                                std::string_view user_agent);
  // GET /api/studies/{study}
  ApiResponse StudyInfo(std::string_view study_id);
  // GET /api/participants/{token}/step
  ApiResponse GetStep(std::string_view token);
  // POST /api/participants/{token}/steps/{step_id}
  ApiResponse SubmitStep(std::string_view token, std::string_view step_id, std::string_view body);

  // POST /api/participants/{token}/withdraw with {"confirm": true}: deletes every row of the
  // participant when the protocol allows withdrawal (else 403).
  ApiResponse Withdraw(std::string_view token, std::string_view body);

  // Experimenters (the HTTP layer checks the admin token first):
  // DELETE /api/admin/studies/{study}/participants/{id}: every row of that participant.
  ApiResponse DeleteParticipant(std::string_view study_id, std::int64_t participant_id);
  // GET /api/admin/studies/{study}: title, open, participant / completed / answer counts.
  ApiResponse AdminStudy(std::string_view study_id);
  // POST /api/admin/studies/{study}/open and /close.
  ApiResponse SetStudyOpen(std::string_view study_id, bool open);
  // Every export table (store/study_export.h), read on one connection.
  base::StatusOr<std::vector<store::Table>> ExportTables();

  // The media URL of a trajectory's video (".mp4") or poster (".jpg").
  std::string MediaUrl(int trajectory, std::string_view extension) const;

  // Writes `line` to the server's log (EngineOptions::log).
  void Log(const std::string& line) const;
  // EngineOptions::clock's time.
  WallClock::time_point Now() const;

  enum class Operation : int;

 private:
  struct BlockPosterior;
  struct Session;
  StudyEngine(Protocol protocol, learner::TrajectorySet set, EngineOptions options);

  // The participant's session, loaded from the database on first use; null for an unknown token.
  base::StatusOr<std::shared_ptr<Session>> FindSession(std::string_view token);
  void ForgetSession(const std::string& token_sha256);

  ApiResponse Submit(Session& session, std::string_view step_id, const nlohmann::json& body);
  nlohmann::json StepJson(const Session& session, int index) const;
  struct NewStep;
  base::StatusOr<NewStep> MakeStep(Session& session, int index, bool declined);
  base::Status EnsureBlockPosterior(Session& session, int block_position);
  nlohmann::json TrajectoryJson(int index) const;
  // A 503 in the words of what failed (`operation`); the cause is logged, not sent.
  ApiResponse StorageFailure(Operation operation, const base::Status& cause) const;
  // A 500 that says nothing of the cause, which is logged.
  ApiResponse InternalError(const base::Status& cause) const;

  Protocol protocol_;
  learner::TrajectorySet set_;
  EngineOptions options_;
  std::unique_ptr<StudyLearner> learner_;
  std::unique_ptr<store::ConnectionPool> pool_;
  std::unique_ptr<FifoGate> learning_gate_;

  std::mutex sessions_mutex_;  // guards the map only; never held during work
  std::unordered_map<std::string, std::shared_ptr<Session>> sessions_;  // by token hash
};

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_ENGINE_H_
