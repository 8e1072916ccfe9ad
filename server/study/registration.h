// Registering a participant (POST /api/studies/{study}/participants): the recruitment ids, the
// retry key, the cap, the counterbalancing slot, the seed, and the first step, in one
// transaction.
#ifndef SERVER_STUDY_REGISTRATION_H_
#define SERVER_STUDY_REGISTRATION_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "base/status.h"
#include "study/study_context.h"

namespace scalestudy::study {

struct Registration {
  std::string token;     // the participant's link is /p/<token>
  bool resumed = false;  // an earlier registration of the same participant or request
  std::int64_t participant = 0;
};

struct RegistrationOptions {
  std::string secret_key;                            // token.h: DeriveToken
  std::optional<std::uint64_t> seed = std::nullopt;  // replaces the protocol's seed
};

// The key of the study's preview link (/s/<study>?preview=<key>): HMAC of the server secret, so
// every server of the database makes the same one and no one can guess it.
std::string PreviewKey(const std::string& secret_key, const std::string& study_id);

// `request`: a JSON object with optional label, prolific_pid, study_id, session_id,
// mturk_worker_id, mturk_assignment_id (non-empty strings of at most 200 characters),
// client_request_id (16 to 64 base64url characters) and preview (the study's PreviewKey: a
// preview participant, who takes no counterbalancing slot and no place under the cap, and may
// register while the study is closed); null or absent fields are ignored.
// A known Prolific id or client_request_id resumes its participant. Errors: kInvalidArgument
// naming the field; kPermissionDenied (field "study") when the study is closed; kConflict
// (field "study") when it is full; storage failures as the store reports them.
base::StatusOr<Registration> Register(const StudyContext& study, const RegistrationOptions& options,
                                      const nlohmann::json& request, std::string_view user_agent);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_REGISTRATION_H_
