#include "study/engine.h"

#include <map>
#include <optional>
#include <thread>
#include <variant>

#include "learner/rng.h"
#include "store/migrations.h"
#include "store/study_store.h"
#include "study/responses.h"
#include "study/step_plan.h"
#include "study/token.h"

namespace scalestudy::study {

// What a request was doing when the database failed (for its 503's words and the log).
enum class StudyEngine::Operation : int {
  kRegister,
  kReadStudy,
  kLoadStep,
  kSaveAnswer,
  kWithdraw,
  kAdminRead,
  kAdminChange
};

namespace {

using base::Status;
using nlohmann::json;

ApiResponse Error(int status, const std::string& field, const std::string& message) {
  return {status, {{"error", {{"field", field}, {"message", message}}}}};
}

// What a client is told when the database fails (full or read-only disk, I/O error), in the
// route's own words; the details (SQL, SQLite's message) go only to the server's log.
using Operation = StudyEngine::Operation;

// What the log calls the operation, and the client's words for its failure.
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
    case Operation::kAdminRead:
      return {"admin read",
              "the study's data could not be read right now; the server's log has the details"};
    case Operation::kAdminChange:
      return {"admin change", "the change could not be saved; the server's log has the details"};
  }
  return {"?", "the server's storage failed"};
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

// 16 to 64 characters of the base64url alphabet.
bool IsClientRequestId(const json& value) {
  if (!value.is_string()) return false;
  const std::string& text = value.get_ref<const std::string&>();
  if (text.size() < 16 || text.size() > 64) return false;
  for (unsigned char c : text)
    if (!std::isalnum(c) && c != '-' && c != '_') return false;
  return true;
}

std::string RandomHex(int bytes) {
  std::vector<std::uint8_t> buffer(static_cast<size_t>(bytes));
  if (!RandomBytes(buffer.data(), buffer.size()).ok()) std::abort();  // no kernel randomness
  return ToHex(buffer);
}

std::uint64_t RandomSeed() {
  std::uint8_t bytes[8];
  if (!RandomBytes(bytes, sizeof(bytes)).ok()) std::abort();
  std::uint64_t seed = 0;
  for (std::uint8_t b : bytes) seed = (seed << 8) | b;
  return seed >> 1;  // fits SQLite's signed 64-bit integers
}

// A participant's learning and validation seed: derived from the study's seed and the
// participant's position in registration order when the study has one, else random.
std::uint64_t ParticipantSeed(std::optional<std::uint64_t> study_seed, std::int64_t slot) {
  if (!study_seed) return RandomSeed();
  return learner::DeriveSeed(*study_seed, {static_cast<std::uint64_t>(slot)}) >> 1;
}

json VectorJson(const learner::Vector& v) { return json(std::vector<double>(v.begin(), v.end())); }

// The stored summary of a learning block's posterior; with `with_samples` also every sample
// (migration 0003 gives the format).
store::PosteriorSnapshotRow SnapshotOf(const learner::Posterior& posterior, int block_position,
                                       int answer_count, bool with_samples) {
  store::PosteriorSnapshotRow row{block_position,
                                  answer_count,
                                  VectorJson(posterior.MeanW()).dump(),
                                  VectorJson(posterior.StdDevW()).dump(),
                                  posterior.MeanAlpha(),
                                  posterior.StdDevAlpha(),
                                  posterior.step_size,
                                  std::nullopt};
  if (with_samples) {
    json alpha = json::array(), delta = json::array(), w = json::array();
    for (const auto& sample : posterior.samples) {
      alpha.push_back(sample.alpha);
      delta.push_back(sample.delta);
      w.push_back(VectorJson(sample.w));
    }
    row.samples_json = json{{"alpha", alpha}, {"delta", delta}, {"w", w}}.dump();
  }
  return row;
}

json FieldsJson(const std::vector<FormField>& fields) {
  json out = json::array();
  for (const auto& f : fields) {
    json field = {{"id", f.id}, {"label", f.label}, {"required", f.required}};
    switch (f.type) {
      case FormField::Type::kChoice:
        field["type"] = "choice";
        field["options"] = f.options;
        break;
      case FormField::Type::kLikert:
        field["type"] = "likert";
        field["labels"] = f.options;
        break;
      case FormField::Type::kText:
        field["type"] = "text";
        field["max_length"] = f.max_length;
        break;
      case FormField::Type::kNumber:
        field["type"] = "number";
        field["min"] = f.min;
        field["max"] = f.max;
        break;
    }
    out.push_back(field);
  }
  return out;
}

std::string Substitute(std::string text, const std::map<std::string, std::string>& values) {
  for (const auto& [key, value] : values) {
    const std::string pattern = "{" + key + "}";
    for (size_t at = text.find(pattern); at != std::string::npos;
         at = text.find(pattern, at + value.size()))
      text.replace(at, pattern.size(), value);
  }
  return text;
}

}  // namespace

// A learning block's answers so far and the posterior they give.
struct StudyEngine::BlockPosterior {
  std::vector<learner::Answer> answers;
  learner::Posterior posterior;
};

// A participant as the engine holds it between requests.
struct StudyEngine::Session {
  std::mutex mutex;    // serialises this participant's requests
  bool stale = false;  // set when a write failed: the next request reloads from the database
  std::string token_sha256;
  store::ParticipantRow row;
  std::vector<int> block_order;
  std::vector<PlannedStep> plan;
  std::vector<store::StepRow> steps;                 // shown so far; the last is current
  std::vector<store::QuizAttemptRow> quiz_attempts;  // of the current step, when a quiz
  std::map<int, BlockPosterior> blocks;              // learning blocks by position, lazily

  const store::StepRow& current() const { return steps.back(); }
};

// The next step, computed before its transaction.
struct StudyEngine::NewStep {
  store::StepRow row;
  std::optional<store::QueryRow> query;
};

StudyEngine::StudyEngine(Protocol protocol, learner::TrajectorySet set, EngineOptions options)
    : protocol_(std::move(protocol)), set_(std::move(set)), options_(std::move(options)) {}

StudyEngine::~StudyEngine() = default;

base::StatusOr<std::unique_ptr<StudyEngine>> StudyEngine::Create(Protocol protocol,
                                                                 learner::TrajectorySet set,
                                                                 EngineOptions options) {
  if (options.secret_key.size() < 16)
    return Status::Error("the server secret must be at least 16 bytes");
  {
    auto db = store::Database::Open(options.database_path);
    if (!db.ok()) return db.status();
    if (auto migrated = store::Migrate(**db); !migrated.ok()) return migrated.status();
    store::StudyStore store(**db);
    if (Status s = store.EnsureStudy(protocol.study_id, protocol.title, protocol.source_text,
                                     Sha256Hex(protocol.source_text), protocol.open);
        !s.ok())
      return s;
    auto sample = store.AnyParticipantToken(protocol.study_id);
    if (!sample.ok()) return sample.status();
    if (sample->has_value() &&
        Sha256Hex(DeriveToken(options.secret_key, (*sample)->first)) != (*sample)->second)
      return Status::Error(
          "the server secret does not match this database (its participants' "
          "links were made with another key): restore the secret file that "
          "belongs to it");
  }
  std::unique_ptr<StudyEngine> engine(
      new StudyEngine(std::move(protocol), std::move(set), std::move(options)));
  auto learner = StudyLearner::Create(engine->protocol_, engine->set_);
  if (!learner.ok()) return learner.status();
  engine->learner_ = std::move(learner).value();
  auto pool = store::ConnectionPool::Open(engine->options_.database_path,
                                          engine->options_.database_connections);
  if (!pool.ok()) return pool.status();
  engine->pool_ = std::move(pool).value();
  const int slots = engine->options_.learning_slots > 0
                        ? engine->options_.learning_slots
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  engine->learning_gate_ = std::make_unique<FifoGate>(slots);
  return engine;
}

ApiResponse StudyEngine::StorageFailure(Operation operation, const Status& cause) const {
  const FailureWords words = WordsFor(operation);
  Log(std::string("storage error (") + words.name + "): " + cause.message());
  return Error(503, "", words.reply);
}

ApiResponse StudyEngine::InternalError(const Status& cause) const {
  Log("internal error: " + cause.message());
  return Error(500, "",
               "something went wrong on the server; please try again, and tell the "
               "researchers if it happens again");
}

void StudyEngine::Log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

WallClock::time_point StudyEngine::Now() const {
  return options_.clock ? options_.clock() : WallClock::now();
}

std::string StudyEngine::MediaUrl(int trajectory, std::string_view extension) const {
  return "/media/" + UrlEncode(protocol_.study_id) + "/" + UrlEncode(set_.ids()[trajectory]) +
         std::string(extension);
}

json StudyEngine::TrajectoryJson(int index) const {
  return {{"id", set_.ids()[index]},
          {"video", MediaUrl(index, ".mp4")},
          {"poster", MediaUrl(index, ".jpg")}};
}

ApiResponse StudyEngine::StudyInfo(std::string_view study_id) {
  if (study_id != protocol_.study_id) return Error(404, "study", "no such study");
  auto db = pool_->Acquire();
  auto open = store::StudyStore(*db).IsOpen(protocol_.study_id);
  if (!open.ok()) return StorageFailure(Operation::kReadStudy, open.status());
  return {200, {{"id", protocol_.study_id}, {"title", protocol_.title}, {"open", *open}}};
}

ApiResponse StudyEngine::AdminStudy(std::string_view study_id) {
  if (study_id != protocol_.study_id) return Error(404, "study", "no such study");
  auto db = pool_->Acquire();
  store::StudyStore store(*db);
  auto open = store.IsOpen(protocol_.study_id);
  if (!open.ok()) return StorageFailure(Operation::kAdminRead, open.status());
  auto counts = store.Counts(protocol_.study_id);
  if (!counts.ok()) return StorageFailure(Operation::kAdminRead, counts.status());
  return {200,
          {{"id", protocol_.study_id},
           {"title", protocol_.title},
           {"open", *open},
           {"participants", counts->participants},
           {"completed", counts->completed},
           {"answers", counts->answers}}};
}

ApiResponse StudyEngine::SetStudyOpen(std::string_view study_id, bool open) {
  if (study_id != protocol_.study_id) return Error(404, "study", "no such study");
  auto db = pool_->Acquire();
  if (Status s = store::StudyStore(*db).SetOpen(protocol_.study_id, open); !s.ok())
    return StorageFailure(Operation::kAdminChange, s);
  return AdminStudy(study_id);
}

ApiResponse StudyEngine::Withdraw(std::string_view token, std::string_view body) {
  const json request = json::parse(body, nullptr, false);
  if (request.is_discarded()) return Error(400, "", "the body is not valid JSON");
  if (!request.is_object() || request.value("confirm", false) != true)
    return Error(422, "confirm", "send {\"confirm\": true} to withdraw and delete your data");
  auto session = FindSession(token);
  if (!session.ok()) return StorageFailure(Operation::kWithdraw, session.status());
  if (!*session) return Error(404, "token", "unknown participant link");
  if (!protocol_.allow_withdrawal)
    return Error(403, "", "this study does not offer withdrawal here; contact the researchers");
  std::lock_guard lock((*session)->mutex);  // no request of theirs runs meanwhile
  auto db = pool_->Acquire();
  auto deleted =
      store::StudyStore(*db).DeleteParticipant(protocol_.study_id, (*session)->row.id, "withdrawn");
  if (!deleted.ok()) return StorageFailure(Operation::kWithdraw, deleted.status());
  (*session)->stale = true;
  ForgetSession((*session)->token_sha256);
  return {200, {{"deleted", *deleted}}};
}

ApiResponse StudyEngine::DeleteParticipant(std::string_view study_id, std::int64_t participant_id) {
  if (study_id != protocol_.study_id) return Error(404, "study", "no such study");
  // The participant's session, if loaded, must not write after the deletion.
  std::shared_ptr<Session> session;
  {
    std::lock_guard lock(sessions_mutex_);
    for (const auto& [sha, s] : sessions_)
      if (s->row.id == participant_id) session = s;
  }
  std::unique_lock<std::mutex> session_lock;
  if (session) session_lock = std::unique_lock(session->mutex);
  auto db = pool_->Acquire();
  auto deleted =
      store::StudyStore(*db).DeleteParticipant(protocol_.study_id, participant_id, "admin");
  if (!deleted.ok()) return StorageFailure(Operation::kAdminChange, deleted.status());
  if (!*deleted) return Error(404, "participant", "no such participant");
  if (session) {
    session->stale = true;
    ForgetSession(session->token_sha256);
  }
  return {200, {{"deleted", true}}};
}

base::StatusOr<std::vector<store::Table>> StudyEngine::ExportTables() {
  auto db = pool_->Acquire();
  return store::ExportAll(*db);
}

ApiResponse StudyEngine::CreateParticipant(std::string_view study_id, std::string_view body,
                                           std::string_view user_agent) {
  if (study_id != protocol_.study_id) return Error(404, "study", "no such study");
  json request = json::object();
  if (!body.empty()) {
    request = json::parse(body, nullptr, false);
    if (request.is_discarded()) return Error(400, "", "the body is not valid JSON");
    if (!request.is_object()) return Error(422, "", "the body must be a JSON object");
  }
  std::map<std::string, std::optional<std::string>> fields = {
      {"prolific_pid", {}},        {"study_id", {}},
      {"session_id", {}},          {"mturk_worker_id", {}},
      {"mturk_assignment_id", {}}, {"label", {}},
      {"client_request_id", {}}};
  for (const auto& [key, value] : request.items()) {
    if (!fields.count(key))
      return Error(422, key,
                   "unknown field (known: label, prolific_pid, study_id, session_id, "
                   "mturk_worker_id, mturk_assignment_id, client_request_id)");
    if (value.is_null()) continue;
    if (key == "client_request_id") {
      if (!IsClientRequestId(value))
        return Error(422, key,
                     "expected 16 to 64 characters of A-Z, a-z, 0-9, '-' and '_' (a random id "
                     "the client keeps for this registration, e.g. 22 base64url characters)");
      fields[key] = value.get<std::string>();
      continue;
    }
    if (!value.is_string() || value.get<std::string>().empty() ||
        value.get<std::string>().size() > 200)
      return Error(422, key, "expected a non-empty string of at most 200 characters");
    fields[key] = value.get<std::string>();
  }
  const bool keep_ids = protocol_.store_recruitment_ids;
  auto db = pool_->Acquire();
  store::StudyStore store(*db);
  auto transaction = store::Transaction::Begin(*db);
  if (!transaction.ok()) return StorageFailure(Operation::kRegister, transaction.status());
  auto open = store.IsOpen(protocol_.study_id);
  if (!open.ok()) return StorageFailure(Operation::kRegister, open.status());
  auto resume = [&](const store::ParticipantRow& existing) -> ApiResponse {
    const std::string token = DeriveToken(options_.secret_key, existing.token_nonce);
    return {200,
            {{"token", token},
             {"url", "/p/" + token},
             {"resumed", true},
             {"participant", existing.id}}};
  };
  if (keep_ids && fields["prolific_pid"]) {
    auto existing = store.FindParticipantByProlificId(protocol_.study_id, *fields["prolific_pid"]);
    if (!existing.ok()) return StorageFailure(Operation::kRegister, existing.status());
    if (existing->has_value()) return resume(**existing);  // the same participant and token
  }
  std::optional<std::string> client_request_sha;
  if (fields["client_request_id"]) {
    // A retried registration (its reply was lost): the participant it made, not a second one.
    client_request_sha = Sha256Hex(*fields["client_request_id"]);
    auto existing = store.FindParticipantByClientRequest(protocol_.study_id, *client_request_sha);
    if (!existing.ok()) return StorageFailure(Operation::kRegister, existing.status());
    if (existing->has_value()) return resume(**existing);
  }
  if (!*open) return Error(403, "study", "this study is closed and does not take new participants");
  if (protocol_.participant_cap) {
    auto active = store.ActiveParticipants(protocol_.study_id);
    if (!active.ok()) return StorageFailure(Operation::kRegister, active.status());
    if (*active >= *protocol_.participant_cap)
      return Error(409, "study",
                   "this study is full (" + std::to_string(*protocol_.participant_cap) +
                       " participants); thank you for your interest");
  }
  auto slot = store.NextCounterbalanceSlot(protocol_.study_id);
  if (!slot.ok()) return StorageFailure(Operation::kRegister, slot.status());
  store::NewParticipant participant;
  participant.study_id = protocol_.study_id;
  participant.token_nonce = RandomHex(16);
  const std::string token = DeriveToken(options_.secret_key, participant.token_nonce);
  participant.token_sha256 = Sha256Hex(token);
  participant.seed = ParticipantSeed(options_.seed ? options_.seed : protocol_.seed, *slot);
  participant.counterbalance_slot = *slot;
  participant.label = fields["label"];
  participant.client_request_sha256 = client_request_sha;
  if (keep_ids) {
    participant.prolific_pid = fields["prolific_pid"];
    participant.prolific_study_id = fields["study_id"];
    participant.prolific_session_id = fields["session_id"];
    participant.mturk_worker_id = fields["mturk_worker_id"];
    participant.mturk_assignment_id = fields["mturk_assignment_id"];
  }
  if (protocol_.store_user_agent && !user_agent.empty())
    participant.user_agent = std::string(user_agent.substr(0, 500));
  auto id = store.InsertParticipant(participant);
  if (!id.ok()) return StorageFailure(Operation::kRegister, id.status());
  const std::vector<int> order = BlockOrder(protocol_, *slot);
  if (Status s = store.InsertBlockOrder(*id, order); !s.ok())
    return StorageFailure(Operation::kRegister, s);
  // The first step (consent) needs no learning, so it is made here, in the same transaction.
  Session fresh;
  fresh.row.id = *id;
  fresh.plan = PlanSteps(protocol_, order);
  auto first = MakeStep(fresh, 0, false);
  if (!first.ok()) return InternalError(first.status());
  first->row.shown_at = UtcTimestamp(Now());
  if (auto step = store.InsertStep(*id, first->row); !step.ok())
    return StorageFailure(Operation::kRegister, step.status());
  if (Status s = (*transaction)->Commit(); !s.ok()) return StorageFailure(Operation::kRegister, s);
  return {201,
          {{"token", token}, {"url", "/p/" + token}, {"resumed", false}, {"participant", *id}}};
}

base::StatusOr<std::shared_ptr<StudyEngine::Session>> StudyEngine::FindSession(
    std::string_view token) {
  if (!LooksLikeToken(token)) return std::shared_ptr<Session>();
  const std::string sha = Sha256Hex(token);
  {
    std::lock_guard lock(sessions_mutex_);
    if (auto it = sessions_.find(sha); it != sessions_.end()) return it->second;
  }
  auto session = std::make_shared<Session>();
  session->token_sha256 = sha;
  {
    auto db = pool_->Acquire();
    store::StudyStore store(*db);
    auto row = store.FindParticipantByTokenHash(sha);
    if (!row.ok()) return row.status();
    if (!row->has_value() || (*row)->study_id != protocol_.study_id)
      return std::shared_ptr<Session>();
    session->row = **row;
    auto order = store.LoadBlockOrder(session->row.id);
    if (!order.ok()) return order.status();
    session->block_order = *order;
    session->plan = PlanSteps(protocol_, session->block_order);
    auto steps = store.LoadSteps(session->row.id);
    if (!steps.ok()) return steps.status();
    session->steps = *steps;
    if (session->steps.empty())
      return Status::Error("participant " + std::to_string(session->row.id) + " has no steps");
    if (session->current().kind == "quiz") {
      auto attempts = store.LoadQuizAttempts(session->current().id);
      if (!attempts.ok()) return attempts.status();
      session->quiz_attempts = *attempts;
    }
  }
  std::lock_guard lock(sessions_mutex_);
  return sessions_.emplace(sha, session).first->second;  // a concurrent load may have won
}

void StudyEngine::ForgetSession(const std::string& token_sha256) {
  std::lock_guard lock(sessions_mutex_);
  sessions_.erase(token_sha256);
}

Status StudyEngine::EnsureBlockPosterior(Session& session, int block_position) {
  if (session.blocks.count(block_position)) return Status::Ok();
  // Replay the block's stored answers with the participant's seed (after a restart).
  std::vector<learner::Answer> answers;
  {
    auto db = pool_->Acquire();
    auto stored = store::StudyStore(*db).LoadLearningAnswers(session.row.id);
    if (!stored.ok()) return stored.status();
    for (const auto& a : *stored) {
      if (a.block_position != block_position) continue;
      const int p = set_.IndexOf(a.trajectory_a), q = set_.IndexOf(a.trajectory_b);
      if (p < 0 || q < 0) return Status::Error("a stored query names a trajectory not in the set");
      answers.push_back({p, q, a.level});
    }
  }
  const int block_index = session.block_order[block_position];
  auto posterior = learner_->Replay(block_index, session.row.seed, block_position, answers);
  if (!posterior.ok()) return posterior.status();
  session.blocks[block_position] = {std::move(answers), std::move(posterior).value()};
  return Status::Ok();
}

base::StatusOr<StudyEngine::NewStep> StudyEngine::MakeStep(Session& session, int index,
                                                           bool declined) {
  NewStep out;
  out.row.index = index;
  out.row.public_id = RandomHex(12);
  const PlannedStep planned = declined ? PlannedStep{StepKind::kComplete} : session.plan[index];
  out.row.kind = ToString(planned.kind);
  json payload;
  switch (planned.kind) {
    case StepKind::kConsent:
      payload["consent"] = {{"version", protocol_.consent.version},
                            {"text", protocol_.consent.text}};
      break;
    case StepKind::kInstructions:
      payload["instructions"] = {{"text", protocol_.instructions}};
      break;
    case StepKind::kQuiz: {
      json questions = json::array();
      for (const auto& q : protocol_.quiz)  // the correct answers stay on the server
        questions.push_back({{"id", q.id}, {"question", q.question}, {"options", q.options}});
      payload["quiz"] = {{"questions", questions}};
      break;
    }
    case StepKind::kForm:
      payload["form"] = {{"fields", FieldsJson(protocol_.preference_form)}};
      break;
    case StepKind::kSurvey:
      payload["survey"] = {{"fields", FieldsJson(protocol_.post_survey)}};
      break;
    case StepKind::kQuery: {
      const Block& block = protocol_.blocks[planned.block_index];
      const bool learning = block.role == Block::Role::kLearning;
      int p = 0, q = 1;
      double score = 0.0;
      if (learning) {
        if (Status s = EnsureBlockPosterior(session, planned.block_position); !s.ok()) return s;
        auto query = learner_->SelectQuery(planned.block_index, session.row.seed,
                                           planned.block_position, planned.query_index,
                                           session.blocks[planned.block_position].posterior);
        if (!query.ok()) return query.status();
        p = query->p, q = query->q, score = query->score;
      } else {
        const auto pairs =
            learner_->ValidationQueries(session.row.seed, planned.block_position, block.queries);
        std::tie(p, q) = pairs[static_cast<size_t>(planned.query_index)];
        // The next validation query is already known: the page can warm its videos (learning
        // queries depend on the answer and cannot be known ahead).
        if (planned.query_index + 1 < block.queries) {
          const auto [next_p, next_q] = pairs[static_cast<size_t>(planned.query_index) + 1];
          payload["prefetch"] = {MediaUrl(next_p, ".mp4"), MediaUrl(next_q, ".mp4")};
        }
      }
      const bool scale = block.feedback.kind == FeedbackType::Kind::kScale;
      payload["query"] = {{"block",
                           {{"id", block.id},
                            {"position", planned.block_position},
                            {"role", learning ? "learning" : "validation"}}},
                          {"index", planned.query_index},
                          {"count", block.queries},
                          {"feedback",
                           {{"type", scale ? "scale" : "soft_choice"},
                            {"epsilon", block.feedback.epsilon},
                            {"start", block.feedback.slider_start},
                            {"labels",
                             {{"a", block.feedback.label_a},
                              {"neutral", block.feedback.label_neutral},
                              {"b", block.feedback.label_b}}},
                            {"min_exposure_ms", block.feedback.min_exposure_ms}}},
                          {"require_watched", protocol_.require_videos_watched},
                          {"min_answer_ms", protocol_.min_answer_ms},
                          {"a", TrajectoryJson(p)},
                          {"b", TrajectoryJson(q)}};
      out.row.block_position = planned.block_position;
      out.query = store::QueryRow{planned.block_position,
                                  planned.query_index,
                                  learning ? "learning" : "validation",
                                  scale ? "scale" : "soft_choice",
                                  block.feedback.epsilon,
                                  learning ? learner::ToString(block.algorithm) : "random",
                                  set_.ids()[p],
                                  set_.ids()[q],
                                  score};
      break;
    }
    case StepKind::kRating: {
      if (Status s = EnsureBlockPosterior(session, planned.block_position); !s.ok()) return s;
      const int optimum =
          learner_->LearnedOptimum(session.blocks[planned.block_position].posterior);
      payload["rating"] = {{"block",
                            {{"id", protocol_.blocks[planned.block_index].id},
                             {"position", planned.block_position}}},
                           {"statement", protocol_.rating.statement},
                           {"labels", protocol_.rating.labels},
                           {"trajectory", TrajectoryJson(optimum)}};
      out.row.block_position = planned.block_position;
      break;
    }
    case StepKind::kComplete: {
      json complete = {{"declined", declined}};
      if (!declined) {
        complete["code"] = protocol_.completion.code;
        if (!protocol_.completion.redirect_url_template.empty()) {
          complete["redirect_url"] =
              Substitute(protocol_.completion.redirect_url_template,
                         {{"code", UrlEncode(protocol_.completion.code)},
                          {"prolific_pid", UrlEncode(session.row.prolific_pid.value_or(""))},
                          {"study_id", UrlEncode(session.row.prolific_study_id.value_or(""))},
                          {"session_id", UrlEncode(session.row.prolific_session_id.value_or(""))}});
        }
      }
      payload["complete"] = complete;
      break;
    }
  }
  out.row.payload_json = payload.dump();
  return out;
}

json StudyEngine::StepJson(const Session& session, int index) const {
  const store::StepRow& step = session.steps[static_cast<size_t>(index)];
  json j = json::parse(step.payload_json);
  j["id"] = step.public_id;
  j["kind"] = step.kind;
  j["index"] = step.index;
  j["total"] = static_cast<int>(session.plan.size());
  j["withdrawal"] = protocol_.allow_withdrawal;  // the page offers "withdraw and delete my data"
  if (step.kind == "quiz") {
    const bool current = index + 1 == static_cast<int>(session.steps.size());
    const int attempts = current ? static_cast<int>(session.quiz_attempts.size()) : 0;
    j["quiz"]["attempts"] = attempts;
    json incorrect = json::array();
    if (current && attempts > 0) {
      const json last = json::parse(session.quiz_attempts.back().response_json);
      for (const auto& q : protocol_.quiz)
        if (last["answers"].value(q.id, -1) != q.correct) incorrect.push_back(q.id);
    }
    j["quiz"]["incorrect"] = incorrect;  // of the last attempt: ask these again
  }
  return j;
}

ApiResponse StudyEngine::GetStep(std::string_view token) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto session = FindSession(token);
    if (!session.ok()) return StorageFailure(Operation::kLoadStep, session.status());
    if (!*session) return Error(404, "token", "unknown participant link");
    std::lock_guard lock((*session)->mutex);
    if ((*session)->stale) continue;
    return {200, StepJson(**session, static_cast<int>((*session)->steps.size()) - 1)};
  }
  return Error(503, "", "busy, please retry");
}

ApiResponse StudyEngine::SubmitStep(std::string_view token, std::string_view step_id,
                                    std::string_view body) {
  const json request = json::parse(body, nullptr, false);
  if (request.is_discarded()) return Error(400, "", "the body is not valid JSON");
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto session = FindSession(token);
    if (!session.ok()) return StorageFailure(Operation::kSaveAnswer, session.status());
    if (!*session) return Error(404, "token", "unknown participant link");
    std::lock_guard lock((*session)->mutex);
    if ((*session)->stale) continue;
    ApiResponse response = Submit(**session, step_id, request);
    if (response.status >= 500) {  // what is in memory may be ahead of the database: reload
      (*session)->stale = true;
      ForgetSession((*session)->token_sha256);
    }
    return response;
  }
  return Error(503, "", "busy, please retry");
}

ApiResponse StudyEngine::Submit(Session& session, std::string_view step_id, const json& body) {
  const int current = static_cast<int>(session.steps.size()) - 1;
  int index = -1;
  for (int i = current; i >= 0; --i)
    if (session.steps[static_cast<size_t>(i)].public_id == step_id) index = i;
  if (index < 0) return Error(404, "step_id", "no such step for this participant");
  const std::string request_sha = Sha256Hex(body.dump());
  const store::StepRow& step = session.steps[static_cast<size_t>(index)];
  const std::string kind = step.kind;
  if (step.request_sha256) {  // answered before: the same request again gets the same reply
    if (*step.request_sha256 == request_sha && index < current) {
      ApiResponse replay{200, {{"next", StepJson(session, index + 1)}}};
      if (kind == "quiz") replay.body["correct"] = true;
      return replay;
    }
    ApiResponse conflict = Error(409, "step_id", "this step was already answered");
    conflict.body["current"] = StepJson(session, current);
    return conflict;
  }
  if (step.kind == "complete") {
    ApiResponse conflict = Error(409, "step_id", "the study is complete; nothing more to submit");
    conflict.body["current"] = StepJson(session, current);
    return conflict;
  }
  const PlannedStep planned = session.plan[static_cast<size_t>(index)];
  if (step.kind == "query" && protocol_.min_answer_ms > 0) {
    // Too soon after the query was served (a double click that reached the next question):
    // refused by the server's clock, nothing stored; the page shows the question again.
    const auto shown = ParseUtcTimestamp(step.shown_at);
    const auto elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(
        shown ? Now() - *shown : std::chrono::milliseconds(protocol_.min_answer_ms));
    if (elapsed.count() < protocol_.min_answer_ms) {
      ApiResponse conflict = Error(
          409, "response",
          "answered " + std::to_string(std::max<std::int64_t>(0, elapsed.count())) +
              " ms after the question was shown; answers sooner than " +
              std::to_string(protocol_.min_answer_ms) +
              " ms are not taken (a double click?): please look at the question and answer again");
      conflict.body["current"] = StepJson(session, current);
      return conflict;
    }
  }

  // What this answer writes, checked and computed before the transaction.
  std::function<Status(store::StudyStore&)> write = [](store::StudyStore&) { return Status::Ok(); };
  std::string status = session.row.status == "started" ? "in_progress" : session.row.status;
  bool advance = true, declined = false;
  std::optional<std::pair<int, BlockPosterior>> updated_block;
  std::optional<store::PosteriorSnapshotRow> snapshot;
  std::optional<store::QuizAttemptRow> quiz_attempt;

  auto reject = [](const FieldError& e) { return Error(422, e.field, e.message); };
  // Learning below (this answer's posterior update, the next step's query selection or the
  // rating's optimum, replays after a restart) waits for a slot of the learning gate, once.
  auto is_learning_query = [&](const PlannedStep& s) {
    return s.kind == StepKind::kQuery &&
           protocol_.blocks[s.block_index].role == Block::Role::kLearning;
  };
  const bool learns =
      is_learning_query(planned) || (index + 1 < static_cast<int>(session.plan.size()) &&
                                     (is_learning_query(session.plan[index + 1]) ||
                                      session.plan[index + 1].kind == StepKind::kRating));
  std::optional<FifoGate::Pass> learning_pass;
  if (step.kind == "consent") {
    auto parsed = ParseConsentResponse(body);
    if (auto* e = std::get_if<FieldError>(&parsed)) return reject(*e);
    const bool given = std::get<bool>(parsed);
    declined = !given;
    if (declined) status = "returned";
    write = [&, given](store::StudyStore& s) {
      return s.RecordConsent(session.row.id, protocol_.consent.version, given);
    };
  } else if (step.kind == "instructions") {
    if (auto e = CheckAcknowledgement(body)) return reject(*e);
  } else if (step.kind == "quiz") {
    auto parsed = ParseQuizResponse(body, protocol_.quiz);
    if (auto* e = std::get_if<FieldError>(&parsed)) return reject(*e);
    const QuizResponse& quiz = std::get<QuizResponse>(parsed);
    const int sent = static_cast<int>(session.quiz_attempts.size());
    if (quiz.attempt == sent && sent > 0 &&
        session.quiz_attempts.back().request_sha256 == request_sha)  // a retried wrong attempt
      return {200, {{"next", StepJson(session, current)}, {"correct", false}}};
    if (quiz.attempt != sent + 1) {
      ApiResponse conflict =
          Error(409, "response.attempt", "expected attempt " + std::to_string(sent + 1));
      conflict.body["current"] = StepJson(session, current);
      return conflict;
    }
    bool correct = true;
    for (const auto& q : protocol_.quiz) correct &= quiz.answers.at(q.id) == q.correct;
    quiz_attempt =
        store::QuizAttemptRow{quiz.attempt, request_sha, body["response"].dump(), correct};
    advance = correct;
    write = [&, row = *quiz_attempt](store::StudyStore& s) {
      return s.InsertQuizAttempt(step.id, row);
    };
  } else if (step.kind == "form" || step.kind == "survey") {
    auto parsed = ParseFormResponse(
        body, step.kind == "form" ? protocol_.preference_form : protocol_.post_survey);
    if (auto* e = std::get_if<FieldError>(&parsed)) return reject(*e);
    write = [&, response = std::get<json>(parsed).dump()](store::StudyStore& s) {
      return s.InsertSurvey(step.id, step.kind, response);
    };
  } else if (step.kind == "rating") {
    auto parsed = ParseRatingResponse(body, static_cast<int>(protocol_.rating.labels.size()));
    if (auto* e = std::get_if<FieldError>(&parsed)) return reject(*e);
    const std::string trajectory = json::parse(step.payload_json)["rating"]["trajectory"]["id"];
    write = [&, trajectory, rating = std::get<int>(parsed)](store::StudyStore& s) {
      return s.InsertRating(step.id, planned.block_position, trajectory, rating);
    };
  } else if (step.kind == "query") {
    const Block& block = protocol_.blocks[planned.block_index];
    auto parsed = ParseQueryResponse(body, block.feedback);
    if (auto* e = std::get_if<FieldError>(&parsed)) return reject(*e);
    if (learns) learning_pass.emplace(*learning_gate_);
    const QueryResponse& answer = std::get<QueryResponse>(parsed);
    store::QueryRow query;
    {
      auto db = pool_->Acquire();
      auto loaded = store::StudyStore(*db).LoadQuery(step.id);
      if (!loaded.ok()) return StorageFailure(Operation::kSaveAnswer, loaded.status());
      query = *loaded;
    }
    store::AnswerRow row{answer.level, answer.value,   answer.rt_ms,       answer.slider_start,
                         answer.moved, answer.replays, answer.meta.dump(), std::nullopt,
                         std::nullopt, std::nullopt,   query.score};
    if (block.role == Block::Role::kLearning) {
      // The paper's "between requests": update this block's posterior with the answer (eq. 19)
      // now; the next query is selected from it below, before the response is sent.
      if (Status s = EnsureBlockPosterior(session, planned.block_position); !s.ok())
        return StorageFailure(Operation::kSaveAnswer, s);
      BlockPosterior next = session.blocks[planned.block_position];
      next.answers.push_back(
          {set_.IndexOf(query.trajectory_a), set_.IndexOf(query.trajectory_b), answer.level});
      auto posterior = learner_->Update(planned.block_index, session.row.seed,
                                        planned.block_position, next.answers, &next.posterior);
      if (!posterior.ok()) return InternalError(posterior.status());
      next.posterior = std::move(posterior).value();
      snapshot =
          SnapshotOf(next.posterior, planned.block_position, static_cast<int>(next.answers.size()),
                     static_cast<int>(next.answers.size()) == block.queries);
      row.posterior_mean_w_json = snapshot->mean_w_json;
      row.posterior_mean_alpha = snapshot->mean_alpha;
      row.acceptance_rate = next.posterior.acceptance_rate;
      updated_block.emplace(planned.block_position, std::move(next));
    }
    write = [&, row](store::StudyStore& s) {
      if (Status st = s.InsertAnswer(step.id, row); !st.ok()) return st;
      return snapshot ? s.InsertPosteriorSnapshot(session.row.id, *snapshot) : Status::Ok();
    };
  }

  // The next step (its query selected from the updated posterior) before the transaction.
  std::optional<NewStep> next;
  if (advance) {
    if (learns && !learning_pass) learning_pass.emplace(*learning_gate_);
    std::optional<BlockPosterior> previous;
    if (updated_block) {  // MakeStep reads the block's posterior from the session
      if (session.blocks.count(updated_block->first))
        previous = std::move(session.blocks[updated_block->first]);
      session.blocks[updated_block->first] = updated_block->second;
    }
    auto made = MakeStep(session, index + 1, declined);
    if (updated_block) {  // back as it was until the commit succeeds
      if (previous)
        session.blocks[updated_block->first] = std::move(*previous);
      else
        session.blocks.erase(updated_block->first);
    }
    if (!made.ok()) return InternalError(made.status());
    next = std::move(made).value();
    next->row.shown_at = UtcTimestamp(Now());  // served with this reply, once committed
    learning_pass.reset();                     // the transaction below needs no slot
    if (next->row.kind == "complete" && !declined) status = "completed";
  }

  auto db = pool_->Acquire();
  store::StudyStore store(*db);
  auto transaction = store::Transaction::Begin(*db);
  if (!transaction.ok()) return StorageFailure(Operation::kSaveAnswer, transaction.status());
  if (Status s = write(store); !s.ok()) return StorageFailure(Operation::kSaveAnswer, s);
  const int new_current = advance ? index + 1 : index;
  if (advance) {
    if (Status s = store.MarkStepAnswered(step.id, request_sha, body.dump()); !s.ok())
      return StorageFailure(Operation::kSaveAnswer, s);
    auto id = store.InsertStep(session.row.id, next->row);
    if (!id.ok()) return StorageFailure(Operation::kSaveAnswer, id.status());
    next->row.id = *id;
    if (next->query) {
      if (Status s = store.InsertQuery(*id, *next->query); !s.ok())
        return StorageFailure(Operation::kSaveAnswer, s);
    }
  }
  if (Status s = store.UpdateProgress(session.row.id, new_current, status); !s.ok())
    return StorageFailure(Operation::kSaveAnswer, s);
  if (Status s = (*transaction)->Commit(); !s.ok())
    return StorageFailure(Operation::kSaveAnswer, s);

  // Committed: now the session may move on.
  session.row.status = status;
  session.row.current_step = new_current;
  if (updated_block) session.blocks[updated_block->first] = std::move(updated_block->second);
  if (quiz_attempt) session.quiz_attempts.push_back(*quiz_attempt);
  if (advance) {
    session.steps[static_cast<size_t>(index)].request_sha256 = request_sha;
    session.steps[static_cast<size_t>(index)].response_json = body.dump();
    session.steps.push_back(next->row);
    session.quiz_attempts.clear();
  }
  if (status == "completed" || status == "returned") session.blocks.clear();  // no more learning
  ApiResponse response{200, {{"next", StepJson(session, new_current)}}};
  if (kind == "quiz") response.body["correct"] = advance;
  return response;
}

}  // namespace scalestudy::study
