// The end: the completion code and the recruiter's redirect (after declined consent, the
// protocol's screen-out code and redirect, or only a thank-you). Nothing can be submitted to it.
#include <map>

#include "study/protocol_node.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;
using protocol_parsing::Node;

// {"code", "redirect_url"}: the code required, the redirect https:// when given.
base::Status ParseExitCode(const Node& c, ExitCode& out, std::initializer_list<const char*> keys) {
  SCALESTUDY_RETURN_IF_ERROR(c.ExpectObject());
  SCALESTUDY_RETURN_IF_ERROR(c.OnlyKeys(keys));
  SCALESTUDY_RETURN_IF_ERROR(c.Read(out.code, "code", true));
  SCALESTUDY_RETURN_IF_ERROR(c.Read(out.redirect_url_template, "redirect_url", false));
  if (!out.redirect_url_template.empty() && out.redirect_url_template.rfind("https://", 0) != 0)
    return c["redirect_url"].Error("must start with https://");
  return base::Status::Ok();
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

class CompleteStep final : public StepType {
 public:
  StepKind kind() const override { return StepKind("complete"); }

  // "completion": {"code", "redirect_url", "declined": {"code", "redirect_url"}}, required.
  std::optional<ProtocolSection> section() const override {
    return ProtocolSection{"completion", "{\"code\"}"};
  }
  base::Status ParseSection(const Node& c, Protocol& protocol) const override {
    Completion& completion = protocol.completion;
    SCALESTUDY_RETURN_IF_ERROR(ParseExitCode(c, completion, {"code", "redirect_url", "declined"}));
    if (!c.Has("declined")) return base::Status::Ok();
    return ParseExitCode(c["declined"], completion.declined.emplace(), {"code", "redirect_url"});
  }
  // Last: the plan's last step is its end (the engine completes a participant there).
  PlanPlace place() const override { return PlanPlace::kClosing; }
  void Plan(const PlanContext&, std::vector<PlannedStep>& steps) const override {
    steps.push_back({kind()});
  }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    const Completion& completion = context.study.protocol().completion;
    const store::ParticipantRow& p = context.participant;
    json complete = {{"declined", context.ended_early}};
    // After declined consent: the protocol's screen-out code and redirect, if it has them.
    const ExitCode* exit =
        context.ended_early ? (completion.declined ? &*completion.declined : nullptr) : &completion;
    if (exit) {
      complete["code"] = exit->code;
      if (!exit->redirect_url_template.empty()) {
        complete["redirect_url"] =
            Substitute(exit->redirect_url_template,
                       {{"code", UrlEncode(exit->code)},
                        {"prolific_pid", UrlEncode(p.prolific_pid.value_or(""))},
                        {"study_id", UrlEncode(p.prolific_study_id.value_or(""))},
                        {"session_id", UrlEncode(p.prolific_session_id.value_or(""))}});
      }
    }
    StepPayload out;
    out.payload["complete"] = complete;
    return out;
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext&, const json&) const override {
    return base::Status::Conflict("step_id", "the study is complete; nothing more to submit");
  }
};

}  // namespace

const StepType& CompleteStepType() {
  static const CompleteStep type;
  return type;
}

}  // namespace scalestudy::study
