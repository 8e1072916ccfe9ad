// A query: two trajectories side by side, answered with the block's feedback (scale or soft
// choice). In a learning block the pair is chosen from the block's posterior by the block's
// algorithm (eq. 13 / eq. 14) and the answer updates it (eq. 19) before the next query is
// chosen; in a validation block the pairs are random and fixed per participant.
#include <chrono>

#include "study/responses.h"
#include "study/steps/query_tables.h"
#include "study/steps/step_types.h"

namespace scalestudy::study {
namespace {

using nlohmann::json;

// The stored summary of a learning block's posterior; with `with_samples` also every sample
// (migration 0003 gives the format).
store::PosteriorSnapshotRow SnapshotOf(const learner::Posterior& posterior, int block_position,
                                       int answer_count, bool with_samples) {
  auto vector_json = [](const learner::Vector& v) {
    return json(std::vector<double>(v.begin(), v.end()));
  };
  store::PosteriorSnapshotRow row{block_position,
                                  answer_count,
                                  vector_json(posterior.MeanW()).dump(),
                                  vector_json(posterior.StdDevW()).dump(),
                                  posterior.MeanAlpha(),
                                  posterior.StdDevAlpha(),
                                  posterior.step_size,
                                  std::nullopt,
                                  std::nullopt,
                                  std::nullopt};
  const bool learned_sigma = posterior.learns_sigma();
  if (learned_sigma) {
    row.mean_sigma = posterior.MeanSigma();
    row.sd_sigma = posterior.StdDevSigma();
  }
  if (with_samples) {
    json alpha = json::array(), delta = json::array(), w = json::array(), sigma = json::array();
    for (const auto& sample : posterior.samples) {
      alpha.push_back(sample.alpha);
      delta.push_back(sample.delta);
      w.push_back(vector_json(sample.w));
      sigma.push_back(sample.sigma);
    }
    json samples = {{"alpha", alpha}, {"delta", delta}, {"w", w}};
    if (learned_sigma) samples["sigma"] = sigma;
    row.samples_json = samples.dump();
  }
  return row;
}

}  // namespace

base::Status CheckAnswerNotTooSoon(const AnswerContext& context) {
  const int min_ms = context.study.protocol().min_answer_ms;
  if (min_ms <= 0) return base::Status::Ok();
  const auto shown = ParseUtcTimestamp(context.step.shown_at);
  const auto elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(
      shown ? context.study.Now() - *shown : std::chrono::milliseconds(min_ms));
  if (elapsed.count() >= min_ms) return base::Status::Ok();
  return base::Status::Conflict(
      "response", "answered " + std::to_string(std::max<std::int64_t>(0, elapsed.count())) +
                      " ms after the question was shown; answers sooner than " +
                      std::to_string(min_ms) +
                      " ms are not taken (a double click?): please look at the question and "
                      "answer again");
}

base::StatusOr<QueryResponse> ParseBlockAnswer(const AnswerContext& context, const json& body) {
  if (base::Status s = CheckAnswerNotTooSoon(context); !s.ok()) return s;
  return ParseQueryResponse(
      body, context.study.protocol().blocks[context.planned.block_index.at()].feedback);
}

namespace {

class QueryStep final : public StepType {
 public:
  StepKind kind() const override { return StepKind("query"); }

  // The block's queries, among its questions.
  PlanPlace place() const override { return PlanPlace::kInBlock; }
  void Plan(const PlanContext& at, std::vector<PlannedStep>& steps) const override {
    for (int q = 0; q < at.protocol.blocks[at.block_index.at()].queries; ++q)
      steps.push_back({kind(), at.block_position, at.block_index, QueryIndex(q)});
  }

  bool Learns(const Protocol& protocol, const PlannedStep& planned) const override {
    return protocol.blocks[planned.block_index.at()].role == BlockRole::kLearning;
  }

  base::StatusOr<StepPayload> Payload(const StepContext& context) const override {
    const StudyContext& study = context.study;
    const PlannedStep& planned = context.planned;
    const Block& block = study.protocol().blocks[planned.block_index.at()];
    const bool learning = block.role == BlockRole::kLearning;
    const SeedPath path{context.participant.seed, planned.block_position};
    StepPayload out;
    int p = 0, q = 1;
    double score = 0.0;
    if (learning) {
      auto posterior = context.posterior();
      if (!posterior.ok()) return posterior.status();
      auto query = study.learner().SelectQuery(planned.block_index, path, planned.query_index,
                                               (*posterior)->posterior);
      if (!query.ok()) return query.status();
      p = query->p, q = query->q, score = query->score;
    } else {
      const auto pairs = study.learner().ValidationQueries(path, block.queries);
      std::tie(p, q) = pairs[planned.query_index.at()];
    }
    if (auto prefetch = NextQuestionPrefetch(context)) out.payload["prefetch"] = *prefetch;
    out.payload["query"] = QueryPayload(study, planned, p, q);
    out.served = [row = QueryCells({planned.block_position, planned.query_index, block.role,
                                    block.feedback.kind, block.feedback.epsilon,
                                    learning ? block.algorithm : Algorithm::kRandom,
                                    study.set().ids()[p], study.set().ids()[q], score})](
                     store::Stores& stores, std::int64_t step_id) {
      return store::InsertStepTableRow(stores.db, QueriesTable(), step_id, row);
    };
    return out;
  }

  base::StatusOr<StepWrite> Accept(const AnswerContext& context, const json& body) const override {
    auto answer = ParseBlockAnswer(context, body);
    const StudyContext& study = context.study;
    const PlannedStep& planned = context.planned;
    const Block& block = study.protocol().blocks[planned.block_index.at()];
    if (!answer.ok()) return answer.status();
    StepWrite out;
    std::optional<store::PosteriorSnapshotRow> snapshot;
    ServedQuery query;
    {
      auto db = study.pool().Acquire();
      auto loaded = LoadServedQuery(*db, context.step.id);
      if (!loaded.ok()) return base::Status::Unavailable(loaded.status().message());
      query = *loaded;
    }
    StoredAnswer row;
    row.level = answer->level;
    row.value = answer->value;
    row.rt_ms = answer->rt_ms;
    row.slider_start = answer->slider_start;
    row.moved = answer->moved;
    row.replays = answer->replays;
    row.meta_json = answer->meta.dump();
    row.query_score = query.score;
    if (block.role == BlockRole::kLearning) {
      // The paper's "between requests": update this block's posterior with the answer (eq. 19)
      // now; the next query is selected from it before the response is sent.
      auto previous = context.posterior();
      if (!previous.ok()) return previous.status();
      BlockPosterior next = **previous;
      next.answers.push_back({study.set().IndexOf(query.trajectory_a),
                              study.set().IndexOf(query.trajectory_b), answer->level});
      auto posterior = study.learner().Update(
          planned.block_index, SeedPath{context.participant.seed, planned.block_position},
          next.answers, &next.posterior, next.inherited);
      if (!posterior.ok()) return base::Status::Internal(posterior.status().message());
      next.posterior = std::move(posterior).value();
      const int answered = static_cast<int>(next.answers.size());
      snapshot = SnapshotOf(next.posterior, planned.block_position.value(), answered,
                            answered == block.queries);
      row.posterior_mean_w_json = snapshot->mean_w_json;
      row.posterior_mean_alpha = snapshot->mean_alpha;
      row.posterior_mean_sigma = snapshot->mean_sigma;
      row.acceptance_rate = next.posterior.acceptance_rate;
      context.learned(std::move(next));
    }
    out.write = [row = AnswerCells(row), snapshot, participant = context.participant.id](
                    store::Stores& stores, std::int64_t step_id) {
      if (base::Status s = store::InsertStepTableRow(stores.db, AnswersTable(), step_id, row);
          !s.ok())
        return s;
      return snapshot ? stores.posteriors.InsertPosteriorSnapshot(participant, *snapshot)
                      : base::Status::Ok();
    };
    return out;
  }

  // Its queries, joined (query_tables.h).
  const store::StepTable* table() const override { return &AnswersTable(); }

  // A validation pair, or a learning block's pair that its algorithm fixes in advance (random);
  // an information-gain or max-regret pair is chosen from the answers before it.
  std::optional<std::pair<int, int>> KnownPair(const StepContext& shown,
                                               const PlannedStep& next) const override {
    const StudyContext& study = shown.study;
    const Block& block = study.protocol().blocks[next.block_index.at()];
    const SeedPath path{shown.participant.seed, next.block_position};
    if (block.role == BlockRole::kValidation)
      return study.learner().ValidationQueries(path, block.queries)[next.query_index.at()];
    return study.learner().PlannedQuery(next.block_index, path, next.query_index);
  }
};

}  // namespace

std::optional<json> NextQuestionPrefetch(const StepContext& context) {
  const auto next = NextQuestion(context.study.protocol(), context.planned);
  if (!next) return std::nullopt;
  return PrefetchOf(context, *next);
}

std::optional<json> PrefetchOf(const StepContext& shown, const PlannedStep& next) {
  const auto pair = StepTypeFor(next.kind).KnownPair(shown, next);
  if (!pair || pair->first < 0 || pair->second < 0) return std::nullopt;
  return json{shown.study.MediaUrl(pair->first, ".mp4"),
              shown.study.MediaUrl(pair->second, ".mp4")};
}

json QueryPayload(const StudyContext& study, const PlannedStep& planned, int a, int b) {
  const Protocol& protocol = study.protocol();
  const Block& block = protocol.blocks[planned.block_index.at()];
  return {{"block",
           {{"id", block.id},
            {"position", planned.block_position.value()},
            {"role", std::string(ToString(block.role))}}},
          {"index", ShownPosition(protocol, planned)},
          {"count", ShownQuestions(protocol, planned.block_index)},
          {"feedback",
           {{"type", std::string(ToString(block.feedback.kind))},
            {"epsilon", block.feedback.epsilon},
            {"start", block.feedback.slider_start},
            {"labels",
             {{"a", block.feedback.label_a},
              {"neutral", block.feedback.label_neutral},
              {"b", block.feedback.label_b}}},
            {"min_exposure_ms", block.feedback.min_exposure_ms}}},
          {"require_watched", block.require_watched.value_or(protocol.require_videos_watched)},
          {"min_answer_ms", protocol.min_answer_ms},
          {"a", study.TrajectoryJson(a)},
          {"b", study.TrajectoryJson(b)}};
}

const StepType& QueryStepType() {
  static const QueryStep type;
  return type;
}

}  // namespace scalestudy::study
