#include "study/registration.h"

#include <chrono>
#include <map>

#include "learner/rng.h"
#include "store/stores.h"
#include "study/responses.h"
#include "study/session.h"
#include "study/step_views.h"
#include "study/token.h"
#include "study/utc_time.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;

// 16 to 64 characters of the base64url alphabet.
bool IsClientRequestId(const json& value) {
  if (!value.is_string()) return false;
  const std::string& text = value.get_ref<const std::string&>();
  if (text.size() < 16 || text.size() > 64) return false;
  for (unsigned char c : text)
    if (!std::isalnum(c) && c != '-' && c != '_') return false;
  return true;
}

// A participant's learning and validation seed: derived from the study's seed and the
// participant's position in registration order when the study has one, else random.
base::StatusOr<std::uint64_t> ParticipantSeed(std::optional<std::uint64_t> study_seed,
                                              std::int64_t slot) {
  if (study_seed) return learner::DeriveSeed(*study_seed, {static_cast<std::uint64_t>(slot)}) >> 1;
  std::uint8_t bytes[8];
  if (base::Status s = RandomBytes(bytes, sizeof(bytes)); !s.ok()) return s;
  std::uint64_t seed = 0;
  for (std::uint8_t b : bytes) seed = (seed << 8) | b;
  return seed >> 1;  // fits SQLite's signed 64-bit integers
}

// Whether two texts are equal, in time independent of where they differ.
bool SameText(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char difference = 0;
  for (size_t i = 0; i < a.size(); ++i) difference |= static_cast<unsigned char>(a[i] ^ b[i]);
  return difference == 0;
}

// A failure of the store: kUnavailable (the engine answers 503 in the operation's words).
base::Status Stored(const base::Status& failure) {
  return base::Status::Unavailable(failure.message());
}

using Fields = std::map<std::string, std::optional<std::string>>;

base::StatusOr<Fields> ParseFields(const json& request) {
  Fields fields = {{"prolific_pid", {}},        {"study_id", {}},
                   {"session_id", {}},          {"mturk_worker_id", {}},
                   {"mturk_assignment_id", {}}, {"label", {}},
                   {"client_request_id", {}},   {"preview", {}}};
  if (!request.is_object())
    return base::Status::InvalidArgument("", "the body must be a JSON object");
  for (const auto& [key, value] : request.items()) {
    if (!fields.count(key))
      return base::Status::InvalidArgument(
          key,
          "unknown field (known: label, prolific_pid, study_id, session_id, mturk_worker_id, "
          "mturk_assignment_id, client_request_id, preview)");
    if (value.is_null()) continue;
    if (key == "client_request_id") {
      if (!IsClientRequestId(value))
        return base::Status::InvalidArgument(
            key,
            "expected 16 to 64 characters of A-Z, a-z, 0-9, '-' and '_' (a random id the client "
            "keeps for this registration, e.g. 22 base64url characters)");
    } else if (!value.is_string() || value.get<std::string>().empty() ||
               value.get<std::string>().size() > 200 ||
               !IsPlainText(value.get<std::string>(), /*multiline=*/true)) {
      return base::Status::InvalidArgument(key,
                                           "expected a non-empty string of at most 200 characters, "
                                           "without control characters but line breaks and tabs");
    }
    fields[key] = value.get<std::string>();
  }
  return fields;
}

}  // namespace

std::string PreviewKey(const std::string& secret_key, const std::string& study_id) {
  return DeriveToken(secret_key, "preview:" + study_id);
}

namespace {

// The participant a registration finds already there: the one with this Prolific id (when the
// protocol keeps recruitment ids) or made by this client request id (a retry whose reply was
// lost), with their link. nullopt: a new participant.
base::StatusOr<std::optional<Registration>> FindRegistered(
    store::ParticipantStore& store, const Protocol& protocol, const RegistrationOptions& options,
    Fields& fields, bool preview, const std::optional<std::string>& client_request_sha) {
  auto resume = [&](const store::ParticipantRow& existing) {
    return Registration{DeriveToken(options.secret_key, existing.token_nonce), true, existing.id};
  };
  if (protocol.store_recruitment_ids && fields["prolific_pid"] && !preview) {
    auto existing = store.FindParticipantByProlificId(protocol.study_id, *fields["prolific_pid"]);
    if (!existing.ok()) return Stored(existing.status());
    if (existing->has_value()) return std::optional(resume(**existing));  // the same token
  }
  if (client_request_sha) {
    auto existing = store.FindParticipantByClientRequest(protocol.study_id, *client_request_sha);
    if (!existing.ok()) return Stored(existing.status());
    if (existing->has_value()) return std::optional(resume(**existing));
  }
  return std::optional<Registration>();
}

// Refuses a new participant of a closed or full study; a preview may be taken of either (before
// the study opens, for an ethics board).
base::Status CheckTakesParticipants(store::ParticipantStore& store, const Protocol& protocol,
                                    bool open, bool preview) {
  if (preview) return base::Status::Ok();
  if (!open)
    return base::Status::PermissionDenied(
        "study", "this study is closed and does not take new participants");
  if (!protocol.participant_cap) return base::Status::Ok();
  auto active = store.ActiveParticipants(protocol.study_id);
  if (!active.ok()) return Stored(active.status());
  if (*active >= *protocol.participant_cap)
    return base::Status::Conflict("study", "this study is full (" +
                                               std::to_string(*protocol.participant_cap) +
                                               " participants); thank you for your interest");
  return base::Status::Ok();
}

// A new participant's row at counterbalancing slot `slot`, and their link.
struct NewRegistration {
  store::NewParticipant row;
  std::string token;
};

base::StatusOr<NewRegistration> NewParticipantAt(const StudyContext& study,
                                                 const RegistrationOptions& options, Fields& fields,
                                                 long long slot, bool preview,
                                                 std::string_view user_agent) {
  const Protocol& protocol = study.protocol();
  std::uint8_t nonce[16];
  if (base::Status s = RandomBytes(nonce, sizeof(nonce)); !s.ok()) return s;
  auto seed = ParticipantSeed(options.seed ? options.seed : protocol.seed, slot);
  if (!seed.ok()) return seed.status();
  NewRegistration out;
  store::NewParticipant& participant = out.row;
  participant.study_id = protocol.study_id;
  participant.token_nonce = ToHex(nonce);
  out.token = DeriveToken(options.secret_key, participant.token_nonce);
  participant.token_sha256 = Sha256Hex(out.token);
  participant.seed = *seed;
  participant.counterbalance_slot = slot;
  if (!protocol.conditions.empty())  // with the slot, in this transaction: balanced and atomic
    participant.condition =
        protocol.conditions[static_cast<size_t>(ConditionOfSlot(protocol, slot))].id;
  participant.label = fields["label"];
  participant.preview = preview;
  participant.protocol_version = study.protocol_version();
  participant.created_at = UtcTimestamp(study.Now());
  if (protocol.store_recruitment_ids) {
    participant.prolific_pid = fields["prolific_pid"];
    participant.prolific_study_id = fields["study_id"];
    participant.prolific_session_id = fields["session_id"];
    participant.mturk_worker_id = fields["mturk_worker_id"];
    participant.mturk_assignment_id = fields["mturk_assignment_id"];
  }
  if (protocol.store_user_agent && !user_agent.empty())
    participant.user_agent = std::string(user_agent.substr(0, 500));
  return out;
}

// Participant `id`'s block order (of `slot`) and first step: consent needs no learning, so it is
// made here, in the registration's transaction.
base::Status InsertOrderAndFirstStep(const StudyContext& study, store::ParticipantStore& store,
                                     std::int64_t id, long long slot) {
  const std::vector<int> order = BlockOrder(study.protocol(), slot);
  if (base::Status s = store.InsertBlockOrder(id, order); !s.ok()) return Stored(s);
  Session fresh;
  fresh.row.id = id;
  fresh.plan = PlanSteps(study.protocol(), order);
  const PosteriorSource no_posterior = [] {
    return base::StatusOr<const BlockPosterior*>(
        base::Status::Internal("the first step has no posterior"));
  };
  auto first = MakeStep(study, fresh, 0, false, no_posterior);
  if (!first.ok()) return first.status();
  if (first->served)  // consent, always first (a required section), stores nothing when served
    return base::Status::Internal("the first step's kind stores rows when served");
  first->row.shown_at = UtcTimestamp(study.Now());
  if (auto step = store.InsertStep(id, first->row); !step.ok()) return Stored(step.status());
  return base::Status::Ok();
}

}  // namespace

base::StatusOr<Registration> Register(const StudyContext& study, const RegistrationOptions& options,
                                      const json& request, std::string_view user_agent) {
  auto parsed = ParseFields(request);
  if (!parsed.ok()) return parsed.status();
  Fields& fields = *parsed;
  const Protocol& protocol = study.protocol();
  auto db = study.pool().Acquire();
  store::ParticipantStore store(*db);
  const bool preview = fields["preview"].has_value();
  if (preview && !SameText(*fields["preview"], PreviewKey(options.secret_key, protocol.study_id)))
    return base::Status::InvalidArgument("preview", "this is not the study's preview link");
  auto transaction = store::Transaction::Begin(*db);
  if (!transaction.ok()) return Stored(transaction.status());
  // The slot first: taking it locks the study's counter until the commit, so concurrent
  // registrations (through any server on the database) run the checks below one at a time, and
  // a registration that does not insert (a resume, a refusal) rolls it back. A preview takes
  // none of the study's slots: the previews so far (so previews see the block orders in turn).
  // Participants past participants.max_minutes are timed out first, so that their slots are
  // free for this registration (the rule: docs/operations.md, "Prolific").
  if (protocol.max_minutes && !preview) {
    auto timed_out = store.TimeOutOverdue(
        protocol.study_id, UtcTimestamp(study.Now() - std::chrono::minutes(*protocol.max_minutes)));
    if (!timed_out.ok()) return Stored(timed_out.status());
  }
  auto slot = preview ? store.PreviewParticipants(protocol.study_id)
                      : store.TakeCounterbalanceSlot(protocol.study_id);
  if (!slot.ok()) return Stored(slot.status());
  auto open = store::AdminStore(*db).IsOpen(protocol.study_id);
  if (!open.ok()) return Stored(open.status());
  std::optional<std::string> client_request_sha;
  if (fields["client_request_id"]) client_request_sha = Sha256Hex(*fields["client_request_id"]);
  auto registered = FindRegistered(store, protocol, options, fields, preview, client_request_sha);
  if (!registered.ok()) return registered.status();
  if (*registered) return **registered;
  if (base::Status s = CheckTakesParticipants(store, protocol, *open, preview); !s.ok()) return s;
  auto made = NewParticipantAt(study, options, fields, *slot, preview, user_agent);
  if (!made.ok()) return made.status();
  made->row.client_request_sha256 = client_request_sha;
  auto id = store.InsertParticipant(made->row);
  if (!id.ok()) return Stored(id.status());
  if (base::Status s = InsertOrderAndFirstStep(study, store, *id, *slot); !s.ok()) return s;
  if (base::Status s = (*transaction)->Commit(); !s.ok()) return Stored(s);
  return Registration{made->token, false, *id};
}

}  // namespace scalestudy::study
