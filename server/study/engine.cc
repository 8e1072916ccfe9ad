#include "study/engine.h"

#include <chrono>
#include <exception>
#include <thread>

#include "store/stores.h"
#include "study/client_events.h"
#include "study/current_step_detail.h"
#include "study/step_views.h"
#include "study/steps/step_type.h"
#include "study/token.h"
#include "study/utc_time.h"

namespace scalestudy::study {

enum class StudyEngine::Operation : int {
  kRegister,
  kReadStudy,
  kLoadStep,
  kSaveAnswer,
  kWithdraw,
  kSaveEvents,
  kAdminRead,
  kAdminChange
};

namespace {

using nlohmann::json;
using Operation = StudyEngine::Operation;

// What the log calls the operation, and the client's words for its storage failure.
struct FailureWords {
  const char* name;
  const char* reply;
};

FailureWords WordsFor(Operation operation) {
  switch (operation) {
    case Operation::kRegister:
      return {"registration",
              "registration is not possible right now; please try again in a minute"};
    case Operation::kReadStudy:
      return {"study info",
              "the study could not be looked up right now; please try again in a minute"};
    case Operation::kLoadStep:
      return {"loading a step",
              "your current step could not be loaded right now; please reload the page in a "
              "moment"};
    case Operation::kSaveAnswer:
      return {"saving an answer",
              "the answer could not be saved; please send it again in a moment (nothing was "
              "recorded)"};
    case Operation::kWithdraw:
      return {"withdrawal",
              "your withdrawal could not be completed right now; please try again in a moment "
              "(nothing was deleted)"};
    case Operation::kSaveEvents:
      return {"client events", "the page's events could not be saved right now"};
    case Operation::kAdminRead:
      return {"admin read",
              "the study's data could not be read right now; the server's log has the details"};
    case Operation::kAdminChange:
      return {"admin change", "the change could not be saved; the server's log has the details"};
  }
  return {"?", "the server's storage failed"};
}

const base::Status kBusy = base::Status::Unavailable("busy, please retry");

// A request for a participant may find their session stale (reloaded on the next attempt) or
// lose a race with another server's write (read again, once more).
constexpr int kAttempts = 3;

// ParticipantStore::UpdateProgress's refusal: another server wrote the participant first.
bool IsRevisionConflict(const base::Status& status) {
  return status.code() == base::StatusCode::kConflict && status.field() == "revision";
}

base::Status UnknownLink() { return base::Status::NotFound("token", "unknown participant link"); }

// Runs `operation`, turning an exception (a bug: nothing in the engine should throw) into
// kInternal, so that none crosses the engine's API.
template <typename Result, typename Operation>
Result NoThrow(const StudyEngine& engine, Operation operation) {
  try {
    return operation();
  } catch (const std::exception& e) {
    engine.Log(std::string("internal error: exception: ") + e.what());
  } catch (...) {
    engine.Log("internal error: unknown exception");
  }
  return base::Status::Internal(
      "something went wrong on the server; please try again, and tell the researchers if it "
      "happens again");
}

}  // namespace

StudyEngine::StudyEngine(std::unique_ptr<StudyContext> study, EngineOptions options)
    : study_(std::move(study)),
      options_(std::move(options)),
      sessions_(*study_, [this](int version) { return VersionContext(version); }) {
  const int slots = options_.learning_slots > 0
                        ? options_.learning_slots
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  learning_gate_ = std::make_unique<FifoGate>(slots);
}

StudyEngine::~StudyEngine() = default;

base::StatusOr<std::unique_ptr<StudyEngine>> StudyEngine::Create(Protocol protocol,
                                                                 learner::TrajectorySet set,
                                                                 EngineOptions options) {
  if (options.secret_key.size() < 16)
    return base::Status::InvalidArgument("secret_key",
                                         "the server secret must be at least 16 bytes");
  auto study = StudyContext::Open(std::move(protocol), std::move(set),
                                  {.database = options.database,
                                   .database_connections = options.database_connections,
                                   .log = options.log,
                                   .clock = options.clock});
  if (!study.ok()) return study.status();
  {
    auto db = (*study)->pool().Acquire();
    auto sample = store::ParticipantStore(*db).AnyParticipantToken((*study)->study_id());
    if (!sample.ok()) return sample.status();
    if (sample->has_value() &&
        Sha256Hex(DeriveToken(options.secret_key, (*sample)->first)) != (*sample)->second)
      return base::Status::Error(
          "the server secret does not match this database (its participants' links were made "
          "with another key): restore the secret file that belongs to it");
    // Every server on the database must make the same links: the first one's secret is
    // recorded (as a fingerprint: a copy of the database still gives no working links), and a
    // server with another one refuses to start, participants or not.
    auto settled = store::AdminStore(*db).SettleLinkSecretFingerprint(
        LinkSecretFingerprint(options.secret_key));
    if (!settled.ok()) return settled.status();
    if (*settled != LinkSecretFingerprint(options.secret_key))
      return base::Status::Error(
          "the server secret is not the one the other servers of this database use (their "
          "participant links would not work here): give every server the same secret file");
  }
  return std::unique_ptr<StudyEngine>(
      new StudyEngine(std::move(study).value(), std::move(options)));
}

base::StatusOr<const StudyContext*> StudyEngine::VersionContext(int version) {
  if (version == study_->protocol_version()) return study_.get();
  std::lock_guard lock(versions_mutex_);
  if (auto it = older_versions_.find(version); it != older_versions_.end()) return it->second.get();
  // A participant of an earlier version (or of a later one, stored by another server): its
  // stored text, loaded once.
  auto db = study_->pool().Acquire();
  auto versions = store::ProtocolVersionStore(*db).Versions(study_->study_id());
  if (!versions.ok()) return base::Status::Unavailable(versions.status().message());
  for (const auto& row : *versions) {
    if (row.version != version) continue;
    auto context = study_->ForVersion(row);
    if (!context.ok())
      return base::Status::Internal("protocol version " + std::to_string(version) +
                                    " cannot be served: " + context.status().message());
    return older_versions_.emplace(version, std::move(context).value()).first->second.get();
  }
  return base::Status::Internal("study '" + study_->study_id() + "' has no protocol version " +
                                std::to_string(version));
}

base::Status StudyEngine::StorageFailure(Operation operation, const base::Status& cause) const {
  const FailureWords words = WordsFor(operation);
  Log(std::string("storage error (") + words.name + "): " + cause.message());
  return base::Status::Unavailable(words.reply);
}

base::Status StudyEngine::Failure(Operation operation, const base::Status& cause) const {
  switch (cause.code()) {
    case base::StatusCode::kUnavailable:
      return StorageFailure(operation, cause);
    case base::StatusCode::kInternal:
      Log("internal error: " + cause.message());
      return base::Status::Internal(
          "something went wrong on the server; please try again, and tell the researchers if "
          "it happens again");
    default:
      return cause;
  }
}

base::StatusOr<StudyInfo> StudyEngine::Info() {
  return NoThrow<base::StatusOr<StudyInfo>>(*this, [&]() -> base::StatusOr<StudyInfo> {
    auto db = study_->pool().Acquire();
    auto open = store::AdminStore(*db).IsOpen(study_->study_id());
    if (!open.ok()) return StorageFailure(Operation::kReadStudy, open.status());
    return StudyInfo{study_->study_id(), protocol().title, *open, protocol().language};
  });
}

base::StatusOr<StudyProgress> StudyEngine::Progress() {
  return NoThrow<base::StatusOr<StudyProgress>>(*this, [&]() -> base::StatusOr<StudyProgress> {
    auto db = study_->pool().Acquire();
    store::AdminStore store(*db);
    auto open = store.IsOpen(study_->study_id());
    if (!open.ok()) return StorageFailure(Operation::kAdminRead, open.status());
    auto counts = store.Counts(study_->study_id(), StoredStepKinds());
    if (!counts.ok()) return StorageFailure(Operation::kAdminRead, counts.status());
    auto versions = store::ProtocolVersionStore(*db).Versions(study_->study_id());
    if (!versions.ok()) return StorageFailure(Operation::kAdminRead, versions.status());
    return StudyProgress{{study_->study_id(), protocol().title, *open, protocol().language},
                         counts->participants,
                         counts->completed,
                         counts->answers,
                         counts->previews,
                         "/s/" + UrlEncode(study_->study_id()) +
                             "?preview=" + PreviewKey(options_.secret_key, study_->study_id()),
                         study_->protocol_version(),
                         std::move(versions).value()};
  });
}

base::StatusOr<std::int64_t> StudyEngine::DeletePreviews() {
  return NoThrow<base::StatusOr<std::int64_t>>(*this, [&]() -> base::StatusOr<std::int64_t> {
    auto db = study_->pool().Acquire();
    auto deleted = store::ParticipantStore(*db).DeletePreviews(study_->study_id());
    if (!deleted.ok()) return StorageFailure(Operation::kAdminChange, deleted.status());
    // A preview's session still in memory is dropped by its next request's revision check
    // (Current): the participant is gone, and its link is then unknown.
    return *deleted;
  });
}

base::Status StudyEngine::SetStudyOpen(bool open) {
  return NoThrow<base::Status>(*this, [&] {
    auto db = study_->pool().Acquire();
    if (base::Status s = store::AdminStore(*db).SetOpen(study_->study_id(), open); !s.ok())
      return StorageFailure(Operation::kAdminChange, s);
    return base::Status::Ok();
  });
}

base::StatusOr<bool> StudyEngine::HasParticipant(std::string_view token) {
  return NoThrow<base::StatusOr<bool>>(*this, [&]() -> base::StatusOr<bool> {
    auto session = sessions_.Find(token);
    if (!session.ok()) return Failure(Operation::kLoadStep, session.status());
    return *session != nullptr;
  });
}

base::StatusOr<bool> StudyEngine::Withdraw(std::string_view token, const json& body) {
  return NoThrow<base::StatusOr<bool>>(*this, [&]() -> base::StatusOr<bool> {
    if (!body.is_object() || !body.contains("confirm") || body["confirm"] != true)
      return base::Status::InvalidArgument(
          "confirm", "send {\"confirm\": true} to withdraw and delete your data");
    auto session = sessions_.Find(token);
    if (!session.ok()) return Failure(Operation::kWithdraw, session.status());
    if (!*session) return UnknownLink();
    if (!(*session)->study->protocol().allow_withdrawal)
      return base::Status::PermissionDenied(
          "", "this study does not offer withdrawal here; contact the researchers");
    std::lock_guard lock((*session)->mutex);  // no request of theirs runs meanwhile
    auto db = study_->pool().Acquire();
    auto transaction = store::Transaction::Begin(*db);
    if (!transaction.ok()) return StorageFailure(Operation::kWithdraw, transaction.status());
    store::ParticipantStore participants(*db);
    // Withdrawn before completing: their slot goes to the next registration.
    if (IsActive((*session)->row.status)) {
      if (base::Status s = participants.FreeSlot((*session)->row, ParticipantStatus::kWithdrawn);
          !s.ok())
        return StorageFailure(Operation::kWithdraw, s);
    }
    auto deleted = participants.DeleteParticipant(study_->study_id(), (*session)->row.id,
                                                  DeletionReason::kWithdrawn);
    if (!deleted.ok()) return StorageFailure(Operation::kWithdraw, deleted.status());
    if (base::Status s = (*transaction)->Commit(); !s.ok())
      return StorageFailure(Operation::kWithdraw, s);
    (*session)->stale = true;
    sessions_.Forget((*session)->token_sha256);
    return *deleted;
  });
}

base::StatusOr<int> StudyEngine::RecordClientEvents(std::string_view token, const json& body) {
  return NoThrow<base::StatusOr<int>>(*this, [&]() -> base::StatusOr<int> {
    auto batch = ParseClientEvents(body);
    if (!batch.ok()) return batch.status();
    auto session = sessions_.Find(token);
    if (!session.ok()) return Failure(Operation::kSaveEvents, session.status());
    if (!*session) return UnknownLink();
    const std::int64_t participant = (*session)->row.id;  // fixed once loaded: no lock needed
    auto db = study_->pool().Acquire();
    store::ParticipantStore store(*db);
    auto transaction = store::Transaction::Begin(*db);
    if (!transaction.ok()) return StorageFailure(Operation::kSaveEvents, transaction.status());
    auto stored = store.CountClientEvents(participant);
    if (!stored.ok()) return StorageFailure(Operation::kSaveEvents, stored.status());
    if (*stored + static_cast<std::int64_t>(batch->events.size()) > kMaxClientEventsPerParticipant)
      return base::Status::TooManyRequests(
          "events", "this participant has sent the most events a participant may send");
    int added = 0;
    for (const ClientEvent& e : batch->events) {
      auto inserted = store.InsertClientEvent(
          participant, {e.step.value_or(""), e.kind, e.detail_json, e.at_ms, batch->tab, e.seq});
      if (!inserted.ok()) return StorageFailure(Operation::kSaveEvents, inserted.status());
      added += *inserted ? 1 : 0;
    }
    if (base::Status s = (*transaction)->Commit(); !s.ok())
      return StorageFailure(Operation::kSaveEvents, s);
    return added;
  });
}

base::Status StudyEngine::DeleteParticipant(std::int64_t participant_id) {
  return NoThrow<base::Status>(*this, [&] {
    // The participant's session, if loaded, must not write after the deletion.
    std::shared_ptr<Session> session = sessions_.FindLoaded(participant_id);
    std::unique_lock<std::mutex> session_lock;
    if (session) session_lock = std::unique_lock(session->mutex);
    auto db = study_->pool().Acquire();
    auto deleted = store::ParticipantStore(*db).DeleteParticipant(
        study_->study_id(), participant_id, DeletionReason::kAdmin);
    if (!deleted.ok()) return StorageFailure(Operation::kAdminChange, deleted.status());
    if (!*deleted) return base::Status::NotFound("participant", "no such participant");
    if (session) {
      session->stale = true;
      sessions_.Forget(session->token_sha256);
    }
    return base::Status::Ok();
  });
}

base::StatusOr<std::vector<store::Table>> StudyEngine::ExportTables() {
  return NoThrow<base::StatusOr<std::vector<store::Table>>>(
      *this, [&]() -> base::StatusOr<std::vector<store::Table>> {
        auto db = study_->pool().Acquire();
        auto tables = store::ExportAll(*db, study_->study_id(), StoredStepKinds());
        if (!tables.ok()) return StorageFailure(Operation::kAdminRead, tables.status());
        return tables;
      });
}

std::vector<std::string> StudyEngine::ExportTableNames() const {
  return store::ExportTableNames(StoredStepKinds());
}

base::StatusOr<Registration> StudyEngine::CreateParticipant(const json& request,
                                                            std::string_view user_agent) {
  return NoThrow<base::StatusOr<Registration>>(*this, [&]() -> base::StatusOr<Registration> {
    auto registration = Register(
        *study_, {.secret_key = options_.secret_key, .seed = options_.seed}, request, user_agent);
    if (!registration.ok()) return Failure(Operation::kRegister, registration.status());
    return registration;
  });
}

base::StatusOr<bool> StudyEngine::Current(Session& session) {
  if (session.stale) return false;
  auto db = study_->pool().Acquire();
  auto revision = store::ParticipantStore(*db).Revision(session.row.id);
  if (!revision.ok()) return revision.status();
  if (*revision == session.row.revision) return true;
  // Another server answered for this participant (or deleted them): read them again.
  session.stale = true;
  sessions_.Forget(session.token_sha256);
  return false;
}

base::StatusOr<bool> StudyEngine::TimeOutIfOverdue(Session& session) {
  const std::optional<int> limit = session.study->protocol().max_minutes;
  if (!limit || !IsActive(session.row.status)) return true;
  const auto registered = ParseUtcTimestamp(session.row.created_at);
  if (!registered || study_->Now() - *registered <= std::chrono::minutes(*limit)) return true;
  auto db = study_->pool().Acquire();
  auto transaction = store::Transaction::Begin(*db);
  if (!transaction.ok()) return transaction.status();
  base::Status s = store::ParticipantStore(*db).TimeOut(session.row);
  if (s.ok()) s = (*transaction)->Commit();
  if (IsRevisionConflict(s) || !s.ok()) {  // moved on elsewhere, or not stored: read them again
    session.stale = true;
    sessions_.Forget(session.token_sha256);
    if (IsRevisionConflict(s)) return false;
    return s;
  }
  session.row.status = ParticipantStatus::kTimedOut;
  ++session.row.revision;
  session.blocks.clear();  // no more learning
  return true;
}

base::StatusOr<json> StudyEngine::CurrentStep(std::string_view token) {
  return NoThrow<base::StatusOr<json>>(*this, [&]() -> base::StatusOr<json> {
    for (int attempt = 0; attempt < kAttempts; ++attempt) {
      auto session = sessions_.Find(token);
      if (!session.ok()) return Failure(Operation::kLoadStep, session.status());
      if (!*session) return UnknownLink();
      std::lock_guard lock((*session)->mutex);
      auto current = Current(**session);
      if (!current.ok()) return StorageFailure(Operation::kLoadStep, current.status());
      if (!*current) continue;
      auto late = TimeOutIfOverdue(**session);
      if (!late.ok()) return StorageFailure(Operation::kLoadStep, late.status());
      if (!*late) continue;
      if ((*session)->row.status == ParticipantStatus::kTimedOut)
        return TimedOutStepJson(*(*session)->study, **session);
      return StepJson(*(*session)->study, **session, (*session)->current_index());
    }
    return kBusy;
  });
}

base::StatusOr<SubmitReply> StudyEngine::SubmitStep(std::string_view token,
                                                    std::string_view step_id, const json& body) {
  return NoThrow<base::StatusOr<SubmitReply>>(*this, [&]() -> base::StatusOr<SubmitReply> {
    for (int attempt = 0; attempt < kAttempts; ++attempt) {
      auto session = sessions_.Find(token);
      if (!session.ok()) return Failure(Operation::kSaveAnswer, session.status());
      if (!*session) return UnknownLink();
      std::lock_guard lock((*session)->mutex);
      auto current = Current(**session);
      if (!current.ok()) return StorageFailure(Operation::kSaveAnswer, current.status());
      if (!*current) continue;
      auto late = TimeOutIfOverdue(**session);
      if (!late.ok()) return StorageFailure(Operation::kSaveAnswer, late.status());
      if (!*late) continue;
      if ((*session)->row.status == ParticipantStatus::kTimedOut)
        return base::Status::Conflict("participant",
                                      "the time for this study ran out; nothing more is stored")
            .WithDetail(CurrentStepDetail{TimedOutStepJson(*(*session)->study, **session)});
      auto reply = Submit(**session, step_id, body);
      if (!reply.ok() && IsRevisionConflict(reply.status())) {
        // Another server wrote the participant between our read and our commit: nothing of
        // ours was written; read them again and decide afresh (the same answer sent twice gets
        // the stored reply).
        (*session)->stale = true;
        sessions_.Forget((*session)->token_sha256);
        continue;
      }
      if (!reply.ok()) {
        const base::StatusCode code = reply.status().code();
        if (code == base::StatusCode::kUnavailable || code == base::StatusCode::kInternal) {
          // What is in memory may be ahead of the database: reload on the next request.
          (*session)->stale = true;
          sessions_.Forget((*session)->token_sha256);
        }
      }
      return reply;
    }
    return kBusy;
  });
}

// One transaction: the step's own rows, the step answered by this request, the next step and its
// query, the participant's progress.
base::Status StudyEngine::Commit(const Session& session, const store::StepRow& step,
                                 const StepWrite& write, const std::string& body,
                                 const std::string& request_sha, std::optional<NewStep>& next,
                                 ParticipantStatus status) {
  auto db = study_->pool().Acquire();
  store::Stores stores(*db);
  auto transaction = store::Transaction::Begin(*db);
  if (!transaction.ok()) return transaction.status();
  // The revision first: if another server moved the participant on, nothing else is tried.
  int current = next ? next->row.index : step.index;
  if (base::Status s =
          stores.participants.UpdateProgress(session.row.id, session.row.revision, current, status);
      !s.ok())
    return s;
  if (write.write) {
    if (base::Status s = write.write(stores, step.id); !s.ok()) return s;
  }
  if (status == ParticipantStatus::kReturned &&
      session.row.status != ParticipantStatus::kReturned) {
    // Declined consent: their slot goes to the next registration (balance among completers).
    if (base::Status s = stores.participants.FreeSlot(session.row, status); !s.ok()) return s;
  }
  if (next) {
    if (base::Status s = stores.participants.MarkStepAnswered(step.id, request_sha, body); !s.ok())
      return s;
    auto id = stores.participants.InsertStep(session.row.id, next->row);
    if (!id.ok()) return id.status();
    next->row.id = *id;
    if (next->served) {
      if (base::Status s = next->served(stores, *id); !s.ok()) return s;
    }
  }
  return (*transaction)->Commit();
}

namespace {

// The shown step `step_id` of `session` (the current one or an earlier one); -1 for none.
int ShownIndexOf(const Session& session, std::string_view step_id) {
  int index = -1;
  for (int i = session.current_index(); i >= 0; --i)
    if (session.steps[static_cast<size_t>(i)].public_id == step_id) index = i;
  return index;
}

// What an answer's learning holds while it is handled: a slot of the learning gate, taken once
// when a step type first asks for a posterior (this answer's update, the next step's query
// selection or the rating's optimum, replays after a restart) and released before the
// transaction; and this answer's update of its block's posterior.
struct AnswerLearning {
  std::optional<FifoGate::Pass> pass;
  std::optional<BlockPosterior> updated;

  // What a step type hands this answer's update to (AnswerContext::learned).
  PosteriorUpdate Recorder() {
    return [this](BlockPosterior posterior) { updated = std::move(posterior); };
  }
};

// The posterior of the block at `position` as a step type asks for it: this answer's update
// when it is the answered step's block, else the session's (the committed state), replayed from
// the stored answers when it is not in memory.
PosteriorSource PosteriorOf(FifoGate& gate, Session& session, const PlannedStep& answered,
                            AnswerLearning& learning, BlockPosition position) {
  return [&, position]() -> base::StatusOr<const BlockPosterior*> {
    if (!learning.pass) learning.pass.emplace(gate);
    if (learning.updated && answered.block_position == position) return &*learning.updated;
    if (auto it = session.blocks.find(position); it != session.blocks.end()) return &it->second;
    auto replayed = ReplayBlockPosterior(*session.study, session, position);
    if (!replayed.ok()) return replayed.status();
    return &(session.blocks[position] = std::move(replayed).value());
  };
}

// The participant's status once the answer is stored: in progress after their first, returned
// after declining; completed is decided with the next step.
ParticipantStatus StatusAfter(ParticipantStatus status, const StepWrite& write) {
  if (write.flow == StepFlow::kEnd) return ParticipantStatus::kReturned;
  return status == ParticipantStatus::kStarted ? ParticipantStatus::kInProgress : status;
}

// The session after the answer to step `index` is committed: its new revision, status and current
// step, the block's updated posterior, the try kept (kStay) or the next step shown.
void MoveOn(Session& session, int index, const PlannedStep& answered, StepWrite& write,
            AnswerLearning& learning, const std::optional<NewStep>& next, ParticipantStatus status,
            const json& body, const std::string& request_sha) {
  ++session.row.revision;
  session.row.status = status;
  const bool stays = write.flow == StepFlow::kStay;
  session.row.current_step = stays ? index : index + 1;
  if (learning.updated) session.blocks[answered.block_position] = std::move(*learning.updated);
  if (stays) {
    session.tries.push_back({request_sha, body.value("response", json()).dump()});
  } else {
    session.steps[static_cast<size_t>(index)].request_sha256 = request_sha;
    session.steps[static_cast<size_t>(index)].response_json = body.dump();
    session.steps.push_back(next->row);
    session.tries.clear();
  }
  if (!IsActive(status)) session.blocks.clear();  // no more learning
}

// The step after the answer to step `index`, made before the transaction (its query selected
// from the updated posterior) and served with the reply once committed; none when the answer
// stays. `status` becomes completed when the next step is the plan's end.
base::StatusOr<std::optional<NewStep>> NextStepAfter(FifoGate& gate, const StudyContext& server,
                                                     Session& session, int index,
                                                     const StepWrite& write,
                                                     AnswerLearning& learning,
                                                     ParticipantStatus& status) {
  if (write.flow == StepFlow::kStay) return std::optional<NewStep>();
  const PlannedStep& answered = session.plan[static_cast<size_t>(index)];
  const int next_index = index + 1;
  const bool ends = write.flow == StepFlow::kEnd;
  const BlockPosition next_block =
      ends ? BlockPosition() : session.plan[static_cast<size_t>(next_index)].block_position;
  auto made = MakeStep(*session.study, session, next_index, ends,
                       PosteriorOf(gate, session, answered, learning, next_block));
  if (!made.ok()) return made.status();
  made->row.shown_at = UtcTimestamp(server.Now());  // served with this reply, once committed
  if (!ends && next_index + 1 == static_cast<int>(session.plan.size()))  // the plan's end
    status = ParticipantStatus::kCompleted;
  return std::optional<NewStep>(std::move(made).value());
}

// The reply to an identical retry of the request that answered step `index`: as it was then.
SubmitReply ReplayedReply(const Session& session, int index, const StepType& type,
                          const json& body) {
  const PosteriorSource none = []() -> base::StatusOr<const BlockPosterior*> {
    return base::Status::Internal("a replayed reply has no posterior");
  };
  const StepContext context{*session.study, session.row, session.plan[static_cast<size_t>(index)],
                            none};
  return SubmitReply{StepJson(*session.study, session, index + 1), type.ReplayReply(context, body)};
}

}  // namespace

// The generic flow of an answer; the step's own checks and rows are its step type's.
base::StatusOr<SubmitReply> StudyEngine::Submit(Session& session, std::string_view step_id,
                                                const json& body) {
  const int current = session.current_index();
  const int index = ShownIndexOf(session, step_id);
  if (index < 0) return base::Status::NotFound("step_id", "no such step for this participant");
  auto conflict = [&](base::Status status) {
    return std::move(status).WithDetail(
        CurrentStepDetail{StepJson(*session.study, session, current)});
  };
  const std::string request_sha = Sha256Hex(body.dump());
  const store::StepRow& step = session.steps[static_cast<size_t>(index)];
  const StepType& type = StepTypeFor(step.kind);
  if (step.request_sha256) {  // answered before: the same request again gets the same reply
    if (*step.request_sha256 == request_sha && index < current)
      return ReplayedReply(session, index, type, body);
    return conflict(base::Status::Conflict(
        "step_id", "this step was already answered with another answer; go on with current"));
  }
  const PlannedStep& planned = session.plan[static_cast<size_t>(index)];
  AnswerLearning learning;
  const PosteriorSource this_posterior =
      PosteriorOf(*learning_gate_, session, planned, learning, planned.block_position);
  const PosteriorUpdate learned = learning.Recorder();
  const AnswerContext answer{{*session.study, session.row, planned, this_posterior},
                             step,
                             session.tries,
                             request_sha,
                             learned};
  auto accepted = type.Accept(answer, body);
  if (!accepted.ok()) {
    if (accepted.status().code() == base::StatusCode::kConflict) return conflict(accepted.status());
    return Failure(Operation::kSaveAnswer, accepted.status());
  }
  StepWrite& write = *accepted;
  if (write.already_stored)
    return SubmitReply{StepJson(*session.study, session, current), std::move(write.reply)};

  ParticipantStatus status = StatusAfter(session.row.status, write);
  auto next = NextStepAfter(*learning_gate_, *study_, session, index, write, learning, status);
  if (!next.ok()) return Failure(Operation::kSaveAnswer, next.status());
  learning.pass.reset();  // the transaction needs no slot
  if (base::Status s = Commit(session, step, write, body.dump(), request_sha, *next, status);
      !s.ok())
    return IsRevisionConflict(s) ? s : StorageFailure(Operation::kSaveAnswer, s);
  MoveOn(session, index, planned, write, learning, *next, status, body, request_sha);
  return SubmitReply{StepJson(*session.study, session, session.row.current_step),
                     std::move(write.reply)};
}

}  // namespace scalestudy::study
