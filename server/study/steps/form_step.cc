// The preference form (before the queries) and the post-survey (after them): the protocol's
// fields (the post-survey's questions as the participant's condition words them); a response is
// checked field by field and stored as sent (surveys).
#include <set>

#include "store/study_results.h"
#include "study/protocol_node.h"
#include "study/responses.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;
using protocol_parsing::Node;

// [{"id", "label", "type", "required", and the type's "options" | "max_length" | "min", "max"}]
base::Status ParseFields(const Node& list, std::vector<FormField>& out) {
  SCALESTUDY_RETURN_IF_ERROR(list.ExpectArray());
  std::set<std::string> ids;
  for (size_t i = 0; i < list.value().size(); ++i) {
    const Node f = list.At(i);
    SCALESTUDY_RETURN_IF_ERROR(f.ExpectObject());
    SCALESTUDY_RETURN_IF_ERROR(
        f.OnlyKeys({"id", "label", "type", "required", "options", "max_length", "min", "max"}));
    FormField field;
    SCALESTUDY_RETURN_IF_ERROR(f.Read(field.id, "id", true));
    SCALESTUDY_RETURN_IF_ERROR(f.ReadText(field.label, "label", true));
    SCALESTUDY_RETURN_IF_ERROR(f.ReadWord(field.type, "type", true, ParseFormFieldType));
    SCALESTUDY_RETURN_IF_ERROR(f.Read(field.required, "required"));
    if (!ids.insert(field.id).second) return f["id"].Error("duplicate field id '" + field.id + "'");
    switch (field.type) {
      case FormFieldType::kChoice:
      case FormFieldType::kLikert:
        SCALESTUDY_RETURN_IF_ERROR(f.ReadTexts(field.options, "options", true));
        if (field.options.size() < 2) return f["options"].Error("needs at least 2 options");
        break;
      case FormFieldType::kText:
        SCALESTUDY_RETURN_IF_ERROR(f.Read(field.max_length, "max_length", false));
        if (field.max_length < 1 || field.max_length > 10000)
          return f.Error("max_length must be in [1, 10000]");
        break;
      case FormFieldType::kNumber:
        SCALESTUDY_RETURN_IF_ERROR(f.Read(field.min, "min", true));
        SCALESTUDY_RETURN_IF_ERROR(f.Read(field.max, "max", true));
        if (!(field.min < field.max)) return f.Error("min must be less than max");
        break;
    }
    out.push_back(std::move(field));
  }
  return base::Status::Ok();
}

const store::StepTable& SurveysTable();

// A stored form: the post-survey's responses are read by the dashboard and the analysis, the
// preference form's are only exported.
base::Status FilePostSurvey(store::ParticipantResults& participant,
                            const std::vector<store::Cell>& row) {
  const std::string* kind = store::TextCell(SurveysTable(), row, "kind");
  const std::string* response = store::TextCell(SurveysTable(), row, "response_json");
  if (!kind || !response) return base::Status::Error("a surveys row has no kind or response");
  if (*kind == ToString(SurveyStepType().kind()))
    participant.post_surveys_json.push_back(*response);
  return base::Status::Ok();
}

// The participants' wide table's column of a field's answer: "<kind>_<field>" (form_age).
std::string FieldColumnName(const std::vector<store::Cell>& keys) {
  const auto* kind = std::get_if<std::string>(&keys[0]);
  const auto* field = std::get_if<std::string>(&keys[1]);
  return (kind ? *kind : "") + "_" + (field ? *field : "");
}
store::ColumnDoc FieldColumnDoc(const std::vector<store::Cell>& keys) {
  const auto* kind = std::get_if<std::string>(&keys[0]);
  const auto* field = std::get_if<std::string>(&keys[1]);
  const bool form = kind && *kind == ToString(FormStepType().kind());
  return {store::ValueType::kText,
          "",
          "the answer to field " + (field ? *field : "") + " of the " +
              (form ? "preference form" : "post-survey") + " (surveys.csv's value)",
          {}};
}

// A field's allowed answers as the codebook lists them: Likert's numbered options, a choice's
// options, a number's range.
std::string AllowedAnswers(const nlohmann::json& field) {
  std::string answers;
  if (field.contains("options") && field["options"].is_array()) {
    const bool likert = field.value("type", "") == "likert";
    for (size_t i = 0; i < field["options"].size(); ++i)
      answers += (i ? "; " : "") + (likert ? std::to_string(i + 1) + " = " : std::string()) +
                 field["options"][i].get<std::string>();
  } else if (field.value("type", "") == "number") {
    answers = field.value("min", 0.0) == 0 && field.value("max", 0.0) == 0
                  ? ""
                  : "from " + nlohmann::json(field.value("min", 0.0)).dump() + " to " +
                        nlohmann::json(field.value("max", 0.0)).dump();
  }
  return answers;
}

// The codebook's survey fields of every protocol version: where, id, question, type, answers.
std::optional<store::CodebookSection> SurveyFieldsSection(
    const std::vector<store::ProtocolVersionText>& versions) {
  if (versions.empty()) return std::nullopt;
  store::CodebookSection section{
      "Survey fields",
      "The fields of `surveys.csv` (`field`) and of `participants_wide.csv` (`form_<field>`, "
      "`survey_<field>`), as the protocol asks them.",
      {"version", "kind", "field", "question", "type", "answers"},
      {},
      "A between-subject condition may word a question its own way (the protocol's "
      "`conditions[].survey_labels`); the field and its answers are the same."};
  for (const store::ProtocolVersionText& version : versions) {
    for (const StepType* type : {&FormStepType(), &SurveyStepType()}) {
      const char* key = type->section()->key;
      if (!version.protocol.contains(key) || !version.protocol[key].is_array()) continue;
      for (const nlohmann::json& field : version.protocol[key])
        section.rows.push_back({version.version, std::string(ToString(type->kind())),
                                field.value("id", ""), field.value("label", ""),
                                field.value("type", ""), AllowedAnswers(field)});
    }
  }
  return section;
}

// surveys, as migrations/0001 creates it: the preference form's and the post-survey's answers,
// exported one row per field after the ratings.
const store::StepTable& SurveysTable() {
  using store::StepColumnSource;
  using store::ValueType;
  static const store::StepTable table = [] {
    store::StepTable t{
        "surveys",
        "one row per answered field of a preference form or post-survey",
        {{"kind",
          {ValueType::kText,
           "",
           "the preference form (before the queries) or the post-survey",
           {"form", "survey"}}},
         {"field",
          {ValueType::kText, "", "the field's id in the protocol (its question: codebook.md)"},
          StepColumnSource::kJsonMemberName,
          "response_json"},
         {"value",
          {ValueType::kText, "",
           "the answer: a number for Likert (1 .. k) and number fields, else the text or the "
           "chosen option"},
          StepColumnSource::kJsonMemberValue,
          "response_json"},
         store::AnsweredAtColumn("the response")},
        "ratings",
        "",
        {},
        FilePostSurvey};
    t.wide = {{{"kind", "field"}, "value", FieldColumnName, FieldColumnDoc}};
    t.codebook_section = SurveyFieldsSection;
    return t;
  }();
  return table;
}

class FormStep final : public StepType {
 public:
  // The fields of the protocol that a participant (of a condition, or none) is given, shown
  // under `kind`'s name.
  using Fields = std::vector<FormField> (*)(const Protocol&, const std::optional<std::string>&);
  // `key`: the protocol's section of fields, read into `stored`.
  FormStep(StepKind kind, const char* key, std::vector<FormField> Protocol::*stored, Fields fields,
           PlanPlace place)
      : kind_(kind), key_(key), stored_(stored), fields_(fields), place_(place) {}

  StepKind kind() const override { return kind_; }

  // Optional: no fields, no step.
  std::optional<ProtocolSection> section() const override { return ProtocolSection{key_}; }
  base::Status ParseSection(const Node& fields, Protocol& protocol) const override {
    return ParseFields(fields, protocol.*stored_);
  }

  // Once, at its place, when the protocol has fields for it.
  PlanPlace place() const override { return place_; }
  void Plan(const PlanContext& at, std::vector<PlannedStep>& steps) const override {
    if (!fields_(at.protocol, std::nullopt).empty()) steps.push_back({kind_});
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
    out.write = [row = std::vector<store::Cell>{std::string(ToString(kind_)), response->dump()}](
                    store::Stores& stores, std::int64_t step_id) {
      return store::InsertStepTableRow(stores.db, SurveysTable(), step_id, row);
    };
    return out;
  }

  // Both kinds' table (StepTables() lists it once).
  const store::StepTable* table() const override { return &SurveysTable(); }

 private:
  StepKind kind_;
  const char* key_;
  std::vector<FormField> Protocol::*stored_;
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
      StepKind("form"), "preference_form", &Protocol::preference_form,
      [](const Protocol& p, const std::optional<std::string>&) { return p.preference_form; },
      PlanPlace::kOpening);
  return type;
}

const StepType& SurveyStepType() {
  static const FormStep type(StepKind("survey"), "post_survey", &Protocol::post_survey,
                             &PostSurveyOf, PlanPlace::kClosing);
  return type;
}

}  // namespace scalestudy::study
