// The comprehension quiz: every attempt is stored in its table (quiz_attempts, several rows per
// step); a wrong one keeps the participant on the step (a try) and the page asks the wrong
// questions again; the right one continues. Attempts are numbered by the client, so a retried
// request is recognised.
#include <set>

#include "study/protocol_node.h"
#include "study/responses.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;
using protocol_parsing::Node;

class QuizStep final : public StepType {
 public:
  StepKind kind() const override { return StepKind("quiz"); }

  // "quiz": [{"id", "question", "options", "correct", "explanation"}, ...], optional.
  std::optional<ProtocolSection> section() const override { return ProtocolSection{"quiz"}; }
  base::Status ParseSection(const Node& quiz, Protocol& protocol) const override {
    SCALESTUDY_RETURN_IF_ERROR(quiz.ExpectArray());
    std::set<std::string> ids;
    for (size_t i = 0; i < quiz.value().size(); ++i) {
      const Node q = quiz.At(i);
      SCALESTUDY_RETURN_IF_ERROR(q.ExpectObject());
      SCALESTUDY_RETURN_IF_ERROR(
          q.OnlyKeys({"id", "question", "options", "correct", "explanation"}));
      QuizQuestion question;
      SCALESTUDY_RETURN_IF_ERROR(q.Read(question.id, "id", true));
      SCALESTUDY_RETURN_IF_ERROR(q.ReadText(question.question, "question", true));
      SCALESTUDY_RETURN_IF_ERROR(q.ReadTexts(question.options, "options", true));
      SCALESTUDY_RETURN_IF_ERROR(q.ReadText(question.explanation, "explanation", false));
      SCALESTUDY_RETURN_IF_ERROR(q.Read(question.correct, "correct", true));
      if (question.options.size() < 2) return q["options"].Error("needs at least 2 options");
      if (question.correct < 0 || question.correct >= static_cast<int>(question.options.size()))
        return q["correct"].Error("must be the index (from 0) of one of the options: 0 to " +
                                  std::to_string(question.options.size() - 1));
      if (!ids.insert(question.id).second) return q["id"].Error("duplicate question id");
      protocol.quiz.push_back(std::move(question));
    }
    return base::Status::Ok();
  }

  PlanPlace place() const override { return PlanPlace::kOpening; }
  void Plan(const PlanContext& at, std::vector<PlannedStep>& steps) const override {
    if (!at.protocol.quiz.empty()) steps.push_back({kind()});
  }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    json questions = json::array();
    for (const auto& q : context.study.protocol().quiz)  // the correct answers stay here
      questions.push_back({{"id", q.id}, {"question", q.question}, {"options", q.options}});
    StepPayload out;
    out.payload["quiz"] = {{"questions", questions}};
    return out;
  }

  void Present(const Protocol& protocol, std::span<const StepTry> attempts,
               json& step) const override {
    step["quiz"]["attempts"] = attempts.size();
    json incorrect = json::array();      // of the last attempt: ask these again
    json explanations = json::object();  // why, for each of them that has an explanation
    if (!attempts.empty()) {
      const json last = json::parse(attempts.back().response_json, nullptr, false);
      const json* answers =
          last.is_object() && last.contains("answers") ? &last["answers"] : nullptr;
      for (const auto& q : protocol.quiz) {
        if (answers != nullptr && answers->is_object() && answers->value(q.id, -1) == q.correct)
          continue;
        incorrect.push_back(q.id);
        if (!q.explanation.empty()) explanations[q.id] = q.explanation;
      }
    }
    step["quiz"]["incorrect"] = incorrect;
    step["quiz"]["explanations"] = explanations;
    step["quiz"]["instructions"] = protocol.instructions;  // to read again after a wrong answer
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext& context, const json& body) const override {
    const Protocol& protocol = context.study.protocol();
    auto quiz = ParseQuizResponse(body, protocol.quiz);
    if (!quiz.ok()) return quiz.status();
    const int sent = static_cast<int>(context.tries.size());
    StepWrite out;
    if (quiz->attempt == sent && sent > 0 &&
        context.tries.back().request_sha256 == context.request_sha256) {
      out.already_stored = true;  // a retried wrong attempt
      out.flow = StepFlow::kStay;
      out.reply["correct"] = false;
      return out;
    }
    if (quiz->attempt != sent + 1)
      return base::Status::Conflict("response.attempt",
                                    "expected attempt " + std::to_string(sent + 1));
    bool correct = true;
    for (const auto& q : protocol.quiz) {
      const auto answer = quiz->answers.find(q.id);
      correct &= answer != quiz->answers.end() && answer->second == q.correct;
    }
    out.flow = correct ? StepFlow::kAdvance : StepFlow::kStay;
    out.reply["correct"] = correct;
    // The try as the engine keeps it (StepTry): this request's hash and its "response".
    std::vector<store::Cell> row = {std::int64_t{quiz->attempt}, std::int64_t{correct},
                                    body["response"].dump(), context.request_sha256};
    out.write = [row = std::move(row)](store::Stores& stores, std::int64_t step_id) {
      return store::InsertStepTableRow(stores.db, Table(), step_id, row);
    };
    return out;
  }

  json ReplayReply(const StepContext&, const json&) const override { return {{"correct", true}}; }

  base::StatusOr<std::vector<StepTry>> LoadTries(store::Database& db,
                                                 std::int64_t step_id) const override {
    auto rows = store::LoadStepTableRows(db, Table(), step_id);
    if (!rows.ok()) return rows.status();
    std::vector<StepTry> tries;
    for (const auto& row : *rows) {
      const std::string* response = store::TextCell(Table(), row, "response_json");
      const std::string* request_sha256 = store::TextCell(Table(), row, "request_sha256");
      if (response == nullptr || request_sha256 == nullptr)
        return base::Status::Internal("quiz_attempts: a row without its response or hash");
      tries.push_back({*request_sha256, *response});
    }
    return tries;
  }

  const store::StepTable* table() const override { return &Table(); }

 private:
  // quiz_attempts, as migrations/0001 creates it (several rows per step: rows_by "attempt");
  // exported after the surveys.
  static const store::StepTable& Table() {
    using store::ValueType;
    static const store::StepTable table{
        "quiz_attempts",
        "one row per attempt at the comprehension quiz",
        {{"attempt", {ValueType::kInteger, "", "the attempt's number, from 1"}},
         {"correct",
          {ValueType::kBoolean, "", "1 when every question was answered right", {"0", "1"}}},
         {"response",
          {ValueType::kJson, "",
           "the attempt as sent: its number and the chosen option per question id"},
          store::StepColumnSource::kStored,
          "response_json"},
         {"request_sha256",
          {ValueType::kText, "", "the attempt's request, hashed: a retry is recognised"},
          store::StepColumnSource::kUnexported},
         store::AnsweredAtColumn("the attempt")},
        "surveys",
        "attempt"};
    return table;
  }
};

}  // namespace

const StepType& QuizStepType() {
  static const QuizStep type;
  return type;
}

}  // namespace scalestudy::study
