// After a learning block: the trajectory the block's posterior rates best (the learned optimum)
// is shown for a rating on the protocol's labels (ratings).
#include "store/study_results.h"
#include "study/message_catalog.h"
#include "study/protocol_node.h"
#include "study/responses.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;

class RatingStep final : public StepType {
 public:
  StepKind kind() const override { return StepKind("rating"); }

  // "rating": {"statement", "explanation", "labels"}, optional: what it leaves out is the
  // protocol language's (message_catalog.h).
  std::optional<ProtocolSection> section() const override { return ProtocolSection{"rating"}; }
  void ApplyDefaults(Protocol& protocol) const override {
    const std::string& language = protocol.language;
    protocol.rating.statement =
        CatalogText(language, "protocol.rating_statement").get<std::string>();
    protocol.rating.explanation =
        CatalogText(language, "protocol.rating_explanation").get<std::string>();
    protocol.rating.labels =
        CatalogText(language, "protocol.rating_labels").get<std::vector<std::string>>();
  }
  base::Status ParseSection(const protocol_parsing::Node& r, Protocol& protocol) const override {
    Rating& rating = protocol.rating;
    SCALESTUDY_RETURN_IF_ERROR(r.ExpectObject());
    SCALESTUDY_RETURN_IF_ERROR(r.OnlyKeys({"statement", "explanation", "labels"}));
    SCALESTUDY_RETURN_IF_ERROR(r.ReadText(rating.statement, "statement", false));
    SCALESTUDY_RETURN_IF_ERROR(r.ReadText(rating.explanation, "explanation", false));
    SCALESTUDY_RETURN_IF_ERROR(r.ReadTexts(rating.labels, "labels", false));
    if (rating.labels.size() != 5)  // only given labels can be wrong: the defaults are 5
      return r["labels"].Error("a 5-point Likert scale needs 5 labels, not " +
                               std::to_string(rating.labels.size()));
    return base::Status::Ok();
  }

  // After a learning block: the rating of its learned optimum.
  PlanPlace place() const override { return PlanPlace::kAfterBlock; }
  void Plan(const PlanContext& at, std::vector<PlannedStep>& steps) const override {
    if (at.protocol.blocks[at.block_index.at()].role == BlockRole::kLearning)
      steps.push_back({kind(), at.block_position, at.block_index});
  }
  bool Learns(const Protocol&, const PlannedStep&) const override { return true; }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    auto block = context.posterior();
    if (!block.ok()) return block.status();
    const int optimum = context.study.learner().LearnedOptimum((*block)->posterior);
    const Protocol& protocol = context.study.protocol();
    StepPayload out;
    out.payload["rating"] = {{"block",
                              {{"id", protocol.blocks[context.planned.block_index.at()].id},
                               {"position", context.planned.block_position.value()}}},
                             {"statement", protocol.rating.statement},
                             {"explanation", protocol.rating.explanation},
                             {"labels", protocol.rating.labels},
                             {"trajectory", context.study.TrajectoryJson(optimum)}};
    return out;
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext& context, const json& body) const override {
    auto rating =
        ParseRatingResponse(body, static_cast<int>(context.study.protocol().rating.labels.size()));
    if (!rating.ok()) return rating.status();
    // The rated trajectory is the one the step showed.
    const json payload = json::parse(context.step.payload_json, nullptr, false);
    const json::json_pointer kTrajectory("/rating/trajectory/id");
    if (!payload.is_object() || !payload.contains(kTrajectory) || !payload[kTrajectory].is_string())
      return base::Status::Internal("rating step " + std::to_string(context.step.id) +
                                    " has no trajectory in its payload");
    StepWrite out;
    out.write = [row = std::vector<store::Cell>{
                     std::int64_t{context.planned.block_position.value()},
                     payload[kTrajectory].get<std::string>(),
                     std::int64_t{*rating}}](store::Stores& stores, std::int64_t step_id) {
      return store::InsertStepTableRow(stores.db, Table(), step_id, row);
    };
    return out;
  }

  const store::StepTable* table() const override { return &Table(); }

 private:
  // ratings, as migrations/0001 creates it; exported after the participants.
  static const store::StepTable& Table() {
    using store::ValueType;
    static const store::StepTable table = [] {
      store::StepTable t{
          "ratings",
          "one row per rating of a learning block's optimum",
          {store::BlockPositionColumn(),
           store::BlockIdColumn("rating.block.id"),
           {"trajectory",
            {ValueType::kText, "", "the rated trajectory: the block's learned optimum"}},
           {"rating",
            {ValueType::kInteger,
             "",
             "agreement that the trajectory fits the participant's preferences (1 strongly "
             "disagree .. 5 strongly agree)",
             {"1", "2", "3", "4", "5"}}},
           store::ShownAtColumn("the rating"),
           store::AnsweredAtColumn("the rating")},
          "participants",
          "",
          {},
          FileRating};
      t.wide = {{{"block"}, "rating", RatingColumnName, RatingColumnDoc}};
      return t;
    }();
    return table;
  }

  // The participants' wide table's column of a block's rating: "<block>_rating".
  static std::string RatingColumnName(const std::vector<store::Cell>& keys) {
    const auto* block = std::get_if<std::string>(&keys[0]);
    return (block ? *block : "") + "_rating";
  }
  static store::ColumnDoc RatingColumnDoc(const std::vector<store::Cell>& keys) {
    const auto* block = std::get_if<std::string>(&keys[0]);
    return {store::ValueType::kInteger,
            "",
            "the rating (1 .. 5) of block " + (block ? *block : "") + "'s learned optimum",
            {"1", "2", "3", "4", "5"}};
  }

  // A stored rating, for the dashboard and the analysis.
  static base::Status FileRating(store::ParticipantResults& participant,
                                 const std::vector<store::Cell>& row) {
    const std::int64_t* position = store::IntegerCell(Table(), row, "block_position");
    const std::int64_t* rating = store::IntegerCell(Table(), row, "rating");
    if (!position || !rating) return base::Status::Error("a ratings row has no position or rating");
    participant.ratings.emplace_back(static_cast<int>(*position), static_cast<int>(*rating));
    return base::Status::Ok();
  }
};

}  // namespace

const StepType& RatingStepType() {
  static const RatingStep type;
  return type;
}

}  // namespace scalestudy::study
