// libFuzzer target: every JSON request body the API takes, through the code the server runs. The
// first byte picks the route: creating a participant, answering each kind of step (the engine for
// consent and instructions; the step parsers with the Fetch protocol's quiz, preference form,
// post-survey, rating and both feedback types), or withdrawing; the rest is the body. A body must
// be answered with a status, never a crash, and a 2xx only when the parser accepted it.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "http/request_limits.h"
#include "study/engine.h"
#include "study/protocol.h"
#include "study/responses.h"

namespace {

using nlohmann::json;
using namespace scalestudy;

struct Fixture {
  study::Protocol protocol;
  std::unique_ptr<study::StudyEngine> engine;
  std::string token;  // a participant at the consent step, re-made when it moves on
  std::string step_id;

  Fixture() {
    const std::string source = SCALESTUDY_SOURCE_DIR "/study_protocols/fetch_experiment1.json";
    protocol = study::LoadProtocol(source).value();
    protocol.allow_withdrawal = true;
    // Any small set: the bodies do not depend on the trajectories.
    scalestudy::learner::Matrix features = scalestudy::learner::Matrix::Random(12, 3);
    std::vector<std::string> ids;
    for (int i = 0; i < 12; ++i) ids.push_back("t" + std::to_string(i));
    auto set = scalestudy::learner::TrajectorySet::Create(features, {"a", "b", "c"}, ids).value();
    const std::string dir =
        std::filesystem::temp_directory_path() / ("scalestudy_fuzz_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    engine = study::StudyEngine::Create(protocol, std::move(set),
                                        {dir + "/fuzz.sqlite3", std::string(32, 'k'), 2})
                 .value();
  }
  void EnsureParticipantAtConsent() {
    if (!token.empty()) {
      const auto step = engine->CurrentStep(token);
      if (step.ok() && (*step)["kind"] == "consent") return;
    }
    token = engine->CreateParticipant(json::object(), "fuzz").value().token;
    step_id = engine->CurrentStep(token).value()["id"];
  }
};

Fixture& TheFixture() {
  static Fixture* fixture = new Fixture();  // lives for the process, like a server
  return *fixture;
}

// Every refusal has a code and says why.
void ExpectExplained(const scalestudy::base::Status& status) {
  if (!status.ok() && status.message().empty()) __builtin_trap();
}
template <typename T>
void ExpectParsedOrField(const scalestudy::base::StatusOr<T>& parsed) {
  ExpectExplained(parsed.status());
  if (!parsed.ok() && parsed.status().code() != scalestudy::base::StatusCode::kInvalidArgument)
    __builtin_trap();  // a participant's response is refused as an invalid argument
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  Fixture& f = TheFixture();
  const std::string body(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (!http::JsonNestingWithin(body, http::kMaxJsonDepth)) return 0;  // the server's 400
  const int route = data[0] % 9;
  const json parsed = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded()) return 0;  // the server's 400
  if (route == 0) {
    ExpectExplained(f.engine->CreateParticipant(parsed, "fuzz").status());
    return 0;
  }
  if (route == 1 || route == 2) {  // consent step answers, or a withdrawal, through the engine
    f.EnsureParticipantAtConsent();
    ExpectExplained(route == 1 ? f.engine->SubmitStep(f.token, f.step_id, parsed).status()
                               : f.engine->Withdraw(f.token, parsed).status());
    return 0;
  }
  switch (route) {
    case 3:
      ExpectParsedOrField(study::ParseQuizResponse(parsed, f.protocol.quiz));
      break;
    case 4:
      ExpectParsedOrField(study::ParseFormResponse(parsed, f.protocol.preference_form));
      break;
    case 5:
      ExpectParsedOrField(study::ParseFormResponse(parsed, f.protocol.post_survey));
      break;
    case 6:
      ExpectParsedOrField(study::ParseRatingResponse(parsed, 5));
      break;
    case 7:
      ExpectParsedOrField(study::ParseQueryResponse(parsed, f.protocol.blocks[0].feedback));
      ExpectParsedOrField(study::ParseQueryResponse(parsed, f.protocol.blocks[1].feedback));
      break;
    default:
      ExpectExplained(study::CheckAcknowledgement(parsed));
      ExpectParsedOrField(study::ParseConsentResponse(parsed));
  }
  return 0;
}
