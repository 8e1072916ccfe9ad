// The study engine: participants, their step plans and their learning, behind the JSON API's
// operations (docs/api.md). HTTP-independent: each operation takes the request's parsed parts
// and returns a typed result or a base::Status whose code says what went wrong (invalid
// argument with the field, not found, permission denied, conflict, unavailable, internal);
// server/http/api_error.h maps codes to HTTP. No exception leaves these methods.
//
// Concurrency: work for one participant is serialised by that participant's lock; different
// participants run in parallel. Learning (posterior update, query selection) happens under the
// participant's lock only, outside any database transaction, after waiting for a slot of the
// learning gate; each request then writes its rows in one transaction, committed before the
// result exists.
#ifndef SERVER_STUDY_ENGINE_H_
#define SERVER_STUDY_ENGINE_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "base/status.h"
#include "learner/trajectory_set.h"
#include "store/protocol_version_store.h"
#include "store/study_export.h"
#include "study/fifo_gate.h"
#include "study/protocol.h"
#include "study/registration.h"
#include "study/session.h"
#include "study/step_views.h"
#include "study/study_context.h"

namespace scalestudy::study {

struct EngineOptions {
  // The study database: an SQLite file or a PostgreSQL URI (store::Database::Open); migrated
  // before use. Any number of engines (servers) may share a PostgreSQL database.
  std::string database;
  std::string secret_key;  // participant tokens are HMAC(key, nonce); see token.h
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

// The study's state for its participants' page and the experimenters.
struct StudyInfo {
  std::string id, title;
  bool open = true;
  std::string language = "en";  // the pages' (Protocol::language)
};
struct StudyProgress {
  StudyInfo info;
  std::int64_t participants = 0, completed = 0, answers = 0;  // previews left out
  std::int64_t previews = 0;
  std::string preview_link;  // /s/<study>?preview=<key> (registration.h: PreviewKey)
  int protocol_version = 1;  // the one this server registers new participants under
  std::vector<store::ProtocolVersionRow> versions;  // oldest first
};

// The reply to an accepted answer: the step now shown (JSON, docs/api.md) and the step type's
// extra fields (quiz: "correct").
struct SubmitReply {
  nlohmann::json next;
  nlohmann::json fields = nlohmann::json::object();
};

class StudyEngine {
 public:
  // Loads the study into the database (migrating it), checks the protocol and the secret
  // against what is stored, and prepares the learner.
  static base::StatusOr<std::unique_ptr<StudyEngine>> Create(Protocol protocol,
                                                             learner::TrajectorySet set,
                                                             EngineOptions options);
  ~StudyEngine();

  const StudyContext& context() const { return *study_; }
  const Protocol& protocol() const { return study_->protocol(); }
  const learner::TrajectorySet& set() const { return study_->set(); }
  // Writes `line` to the server's log (EngineOptions::log).
  void Log(const std::string& line) const { study_->Log(line); }

  // POST /api/studies/{study}/participants; `request` as registration.h describes.
  base::StatusOr<Registration> CreateParticipant(const nlohmann::json& request,
                                                 std::string_view user_agent);
  // GET /api/studies/{study}
  base::StatusOr<StudyInfo> Info();
  // Whether `token` is the link of one of this study's participants (loaded as the participant
  // routes load them): how a server of several studies finds a link's study. An error only when
  // the database fails.
  base::StatusOr<bool> HasParticipant(std::string_view token);
  // GET /api/participants/{token}/step: the current step's JSON. kNotFound (field "token") for
  // an unknown link.
  base::StatusOr<nlohmann::json> CurrentStep(std::string_view token);
  // POST /api/participants/{token}/steps/{step_id}. kConflict errors carry the current step as
  // their detail ({"current": ...}).
  base::StatusOr<SubmitReply> SubmitStep(std::string_view token, std::string_view step_id,
                                         const nlohmann::json& body);
  // POST /api/participants/{token}/withdraw with {"confirm": true}: deletes every row of the
  // participant when the protocol allows withdrawal (else kPermissionDenied). Whether a row was
  // deleted.
  base::StatusOr<bool> Withdraw(std::string_view token, const nlohmann::json& body);
  // POST /api/participants/{token}/events: stores the page's events (client_events.h) in one
  // transaction, without waiting for the participant's other requests; how many were new (a
  // batch sent again stores nothing). kTooManyRequests once the participant has
  // kMaxClientEventsPerParticipant.
  base::StatusOr<int> RecordClientEvents(std::string_view token, const nlohmann::json& body);

  // Experimenters (the HTTP layer checks the admin credential first):
  // DELETE /api/admin/studies/{study}/participants/{id}: every row of that participant.
  base::Status DeleteParticipant(std::int64_t participant_id);
  // GET /api/admin/studies/{study}: title, open, participant / completed / answer counts.
  base::StatusOr<StudyProgress> Progress();
  // DELETE /api/admin/studies/{study}/previews: every preview participant; how many.
  base::StatusOr<std::int64_t> DeletePreviews();
  // POST /api/admin/studies/{study}/open and /close.
  base::Status SetStudyOpen(bool open);
  // Every export table (store/study_export.h), read on one connection.
  base::StatusOr<std::vector<store::Table>> ExportTables();
  // The names of ExportTables' tables, in its order (store::ExportTableNames).
  std::vector<std::string> ExportTableNames() const;
  // The context serving protocol version `version` (study/protocol_versions.h): the current one,
  // or another stored one, loaded from the database on first use and kept as long as the engine.
  base::StatusOr<const StudyContext*> VersionContext(int version);

  // What a request was doing when the database failed (its kUnavailable message says so).
  enum class Operation : int;

 private:
  StudyEngine(std::unique_ptr<StudyContext> study, EngineOptions options);

  // Whether `session` is what the database holds: false (and the session dropped from the cache)
  // when it was marked stale or another server has written the participant since (revisions).
  base::StatusOr<bool> Current(Session& session);
  // Times out a participant past the protocol's participants.max_minutes (their slot freed):
  // false when another server moved them on first (read them again).
  base::StatusOr<bool> TimeOutIfOverdue(Session& session);
  base::StatusOr<SubmitReply> Submit(Session& session, std::string_view step_id,
                                     const nlohmann::json& body);
  // Writes an accepted answer (and `next`, given its id) in one transaction.
  base::Status Commit(const Session& session, const store::StepRow& step, const StepWrite& write,
                      const std::string& body, const std::string& request_sha,
                      std::optional<NewStep>& next, ParticipantStatus status);
  // A kUnavailable in the words of what failed; the cause is logged, not sent.
  base::Status StorageFailure(Operation operation, const base::Status& cause) const;
  // A failure of `operation`: kUnavailable for the storage's, kInternal (logged, not sent) for
  // the server's, else as it is (the participant's).
  base::Status Failure(Operation operation, const base::Status& cause) const;

  std::unique_ptr<StudyContext> study_;  // the current protocol version
  EngineOptions options_;
  std::mutex versions_mutex_;  // guards older_versions_
  std::map<int, std::unique_ptr<StudyContext>> older_versions_;
  std::unique_ptr<FifoGate> learning_gate_;
  SessionCache sessions_;
};

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_ENGINE_H_
