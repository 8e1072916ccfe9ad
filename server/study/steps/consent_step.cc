// Consent: the protocol's text and version; "I agree" continues, "I do not agree" ends the
// study (the participant's status becomes "returned").
#include "study/protocol_node.h"
#include "study/responses.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

class ConsentStep final : public StepType {
 public:
  StepKind kind() const override { return StepKind("consent"); }

  // "consent": {"version", "text"}, required.
  std::optional<ProtocolSection> section() const override {
    return ProtocolSection{"consent", "{\"version\", \"text\"}"};
  }
  base::Status ParseSection(const protocol_parsing::Node& consent,
                            Protocol& protocol) const override {
    SCALESTUDY_RETURN_IF_ERROR(consent.ExpectObject());
    SCALESTUDY_RETURN_IF_ERROR(consent.OnlyKeys({"version", "text"}));
    SCALESTUDY_RETURN_IF_ERROR(consent.Read(protocol.consent.version, "version", true));
    return consent.ReadText(protocol.consent.text, "text", true);
  }

  // Its answer is the participant's: their consent's version, answer and time.
  std::vector<store::ParticipantColumn> participant_columns() const override {
    using store::ValueType;
    return {{"consent_version",
             "consent_version",
             {ValueType::kText, "", "the consent text's version agreed to"},
             "current_step"},
            {"consent_given",
             "consent_given",
             {ValueType::kBoolean, "", "1 when the participant consented", {"0", "1"}},
             "current_step"},
            {"consent_at",
             "consent_at",
             {ValueType::kTime, "UTC ISO 8601", "when the participant consented"},
             "current_step"}};
  }

  PlanPlace place() const override { return PlanPlace::kOpening; }
  void Plan(const PlanContext&, std::vector<PlannedStep>& steps) const override {
    steps.push_back({kind()});
  }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    const Consent& consent = context.study.protocol().consent;
    StepPayload out;
    out.payload["consent"] = {{"version", consent.version}, {"text", consent.text}};
    return out;
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext& context,
                                   const nlohmann::json& body) const override {
    auto given = ParseConsentResponse(body);
    if (!given.ok()) return given.status();
    StepWrite out;
    out.flow = *given ? StepFlow::kAdvance : StepFlow::kEnd;
    out.write = [participant = context.participant.id,
                 version = context.study.protocol().consent.version,
                 given = *given](store::Stores& stores, std::int64_t) {
      return stores.participants.RecordConsent(participant, version, given);
    };
    return out;
  }
};

}  // namespace

const StepType& ConsentStepType() {
  static const ConsentStep type;
  return type;
}

}  // namespace scalestudy::study
