// The preference form (before the queries) and the post-survey (after them): the protocol's
// fields (the post-survey's questions as the participant's condition words them); a response is
// checked field by field and stored as sent (surveys).
#include "study/responses.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;

class FormStep final : public StepType {
 public:
  // The fields of the protocol that a participant (of a condition, or none) is given, shown
  // under `kind`'s name.
  using Fields = std::vector<FormField> (*)(const Protocol&, const std::optional<std::string>&);
  FormStep(StepKind kind, Fields fields, PlanPlace place)
      : kind_(kind), fields_(fields), place_(place) {}

  StepKind kind() const override { return kind_; }

  // Once, at its place, when the protocol has fields for it.
  void Plan(const PlanContext& at, std::vector<PlannedStep>& steps) const override {
    if (at.place == place_ && !fields_(at.protocol, std::nullopt).empty()) steps.push_back({kind_});
  }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    StepPayload out;
    out.payload[std::string(ToString(kind_))] = {
        {"fields", FieldsJson(fields_(context.study.protocol(), context.participant.condition))}};
    return out;
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext& context, const json& body) const override {
    auto response =
        ParseFormResponse(body, fields_(context.study.protocol(), context.participant.condition));
    if (!response.ok()) return response.status();
    StepWrite out;
    out.write = [kind = kind_, text = response->dump()](store::Stores& stores,
                                                        std::int64_t step_id) {
      return stores.responses.InsertSurvey(step_id, kind, text);
    };
    return out;
  }

 private:
  StepKind kind_;
  Fields fields_;
  PlanPlace place_;
};

}  // namespace

json FieldsJson(const std::vector<FormField>& fields) {
  json out = json::array();
  for (const auto& f : fields) {
    json field = {{"id", f.id},
                  {"label", f.label},
                  {"required", f.required},
                  {"type", std::string(ToString(f.type))}};
    switch (f.type) {
      case FormFieldType::kChoice:
        field["options"] = f.options;
        break;
      case FormFieldType::kLikert:
        field["labels"] = f.options;
        break;
      case FormFieldType::kText:
        field["max_length"] = f.max_length;
        break;
      case FormFieldType::kNumber:
        field["min"] = f.min;
        field["max"] = f.max;
        break;
    }
    out.push_back(field);
  }
  return out;
}

const StepType& FormStepType() {
  static const FormStep type(
      StepKind::kForm,
      [](const Protocol& p, const std::optional<std::string>&) { return p.preference_form; },
      PlanPlace::kOpening);
  return type;
}

const StepType& SurveyStepType() {
  static const FormStep type(StepKind::kSurvey, &PostSurveyOf, PlanPlace::kClosing);
  return type;
}

}  // namespace scalestudy::study
