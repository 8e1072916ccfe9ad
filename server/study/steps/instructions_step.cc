// Instructions: the protocol's text (or the participant's condition's), acknowledged with
// {"response": {}}; nothing stored beside the step's answer.
#include "study/protocol_node.h"
#include "study/responses.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

class InstructionsStep final : public StepType {
 public:
  StepKind kind() const override { return StepKind("instructions"); }

  // "instructions": a text, required (a condition may word its own: protocol.h).
  std::optional<ProtocolSection> section() const override {
    return ProtocolSection{"instructions", "a string"};
  }
  base::Status ParseSection(const protocol_parsing::Node& text, Protocol& protocol) const override {
    if (!text.value().is_string()) return text.Error("expected a string");
    protocol.instructions = text.value().get<std::string>();
    if (protocol.instructions.empty()) return text.Error("must not be empty");
    return text.CheckPlaceholders(protocol.instructions);
  }

  PlanPlace place() const override { return PlanPlace::kOpening; }
  void Plan(const PlanContext&, std::vector<PlannedStep>& steps) const override {
    steps.push_back({kind()});
  }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    StepPayload out;
    out.payload["instructions"] = {
        {"text", InstructionsOf(context.study.protocol(), context.participant.condition)}};
    return out;
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext&,
                                   const nlohmann::json& body) const override {
    if (base::Status s = CheckAcknowledgement(body); !s.ok()) return s;
    return StepWrite{};
  }
};

}  // namespace

const StepType& InstructionsStepType() {
  static const InstructionsStep type;
  return type;
}

}  // namespace scalestudy::study
