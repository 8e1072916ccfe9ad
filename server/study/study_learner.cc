#include "study/study_learner.h"

#include <algorithm>
#include <set>

#include "learner/rng.h"
#include "learner/slider_scale.h"

namespace scalestudy::study {
namespace {

// Independent random streams of one participant.
enum Stream : std::uint64_t { kPosteriorStream = 1, kQueryStream = 2, kValidationStream = 3 };

// The seed of the draws of `stream` at `path`, then `count`.
std::uint64_t SeedOf(SeedPath path, Stream stream, std::uint64_t count) {
  return learner::DeriveSeed(path.participant_seed,
                             {stream, static_cast<std::uint64_t>(path.position.value()), count});
}

}  // namespace

learner::QueryStrategy ToQueryStrategy(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::kInformationGain:
      return learner::QueryStrategy::kInformationGain;
    case Algorithm::kMaxRegret:
      return learner::QueryStrategy::kMaxRegret;
    case Algorithm::kRandom:
      return learner::QueryStrategy::kRandom;
  }
  std::abort();
}

base::StatusOr<std::unique_ptr<StudyLearner>> StudyLearner::Create(
    const Protocol& protocol, const learner::TrajectorySet& set) {
  if (base::Status s = protocol.model.sampler.Validate(); !s.ok()) return s;
  std::unique_ptr<StudyLearner> learner(new StudyLearner(protocol, set));
  for (const Block& block : protocol.blocks) {
    // Blocks with the same slider share one model's tables (a learned sigma's are ~10 MB).
    const auto same = std::find_if(learner->models_.begin(), learner->models_.end(), [&](auto& m) {
      return m.scale().epsilon() == block.feedback.epsilon;
    });
    if (same != learner->models_.end()) {
      const learner::FeedbackModel shared = *same;
      learner->models_.push_back(shared);
      continue;
    }
    auto scale = learner::SliderScale::Create(block.feedback.epsilon);
    if (!scale.ok()) return scale.status();
    auto model = protocol.model.learned_sigma
                     ? learner::FeedbackModel::CreateLearned(*scale, *protocol.model.learned_sigma)
                     : learner::FeedbackModel::Create(*scale, protocol.model.sigma);
    if (!model.ok()) return model.status();
    learner->models_.push_back(*model);
  }
  for (size_t b = 0; b < protocol.blocks.size(); ++b) {
    const learner::QueryStrategy strategy = protocol.blocks[b].role == BlockRole::kLearning
                                                ? ToQueryStrategy(protocol.blocks[b].algorithm)
                                                : learner::QueryStrategy::kRandom;
    learner->selectors_.push_back(learner::CreateQuerySelector(strategy, set, learner->models_[b]));
    learner->samplers_.emplace_back(set, learner->models_[b], learner->alpha_prior_,
                                    protocol.model.sampler);
  }
  const long long pairs = static_cast<long long>(set.size()) * (set.size() - 1) / 2;
  for (const Block& block : protocol.blocks) {
    if (block.role == BlockRole::kValidation && block.queries > pairs)
      return base::Status::Error("block '" + block.id + "' asks for more validation queries (" +
                                 std::to_string(block.queries) + ") than there are pairs");
  }
  return learner;
}

base::StatusOr<learner::Posterior> StudyLearner::Update(
    BlockIndex block, SeedPath path, std::span<const learner::Answer> answers,
    const learner::Posterior* previous, std::span<const learner::ModelledAnswer> inherited) const {
  const learner::PosteriorSampler& sampler = samplers_[block.at()];
  learner::Rng rng(SeedOf(path, kPosteriorStream, answers.size()));
  // The chain's buffers, kept per request thread (the sampler is shared and const).
  thread_local learner::SamplerScratch scratch;
  learner::Posterior posterior;
  base::Status sampled;
  if (inherited.empty()) {
    sampled = sampler.SampleInto(answers, rng, previous, posterior, scratch);
  } else {
    // Eq. 19 over the inherited answers and this block's, each under its own block's model.
    std::vector<learner::ModelledAnswer> all(inherited.begin(), inherited.end());
    for (const learner::Answer& a : answers) all.push_back({a, &models_[block.at()]});
    sampled = sampler.SampleInto(all, rng, previous, posterior, scratch);
  }
  if (!sampled.ok()) return sampled;
  return posterior;
}

base::StatusOr<learner::Posterior> StudyLearner::Replay(BlockIndex block, SeedPath path,
                                                        std::span<const learner::Answer> answers,
                                                        const PosteriorStart& start) const {
  auto posterior = start.posterior
                       ? base::StatusOr<learner::Posterior>(*start.posterior)
                       : Update(block, path, answers.first(0), nullptr, start.inherited);
  for (size_t k = 1; posterior.ok() && k <= answers.size(); ++k) {
    const learner::Posterior previous = std::move(posterior).value();
    posterior = Update(block, path, answers.first(k), &previous, start.inherited);
  }
  return posterior;
}

base::StatusOr<PosteriorStart> StudyLearner::StartOf(
    std::span<const int> block_order, SeedPath path,
    const std::vector<std::vector<learner::Answer>>& answers_by_position) const {
  const int block_index = block_order[path.position.at()];
  const int prior_index = protocol_.blocks[static_cast<size_t>(block_index)].prior_index;
  if (prior_index < 0) return PosteriorStart{};
  const auto found = std::find(block_order.begin(), block_order.end(), prior_index);
  const int prior_position = static_cast<int>(found - block_order.begin());
  if (found == block_order.end() || prior_position >= path.position.value())
    return base::Status::Error("block '" + protocol_.blocks[static_cast<size_t>(block_index)].id +
                               "' continues from block '" +
                               protocol_.blocks[static_cast<size_t>(prior_index)].id +
                               "', which is not earlier in the participant's block order");
  const SeedPath prior_path{path.participant_seed, BlockPosition(prior_position)};
  auto prior_start = StartOf(block_order, prior_path, answers_by_position);
  if (!prior_start.ok()) return prior_start.status();
  const std::vector<learner::Answer> none;
  const std::vector<learner::Answer>& prior_answers =
      static_cast<size_t>(prior_position) < answers_by_position.size()
          ? answers_by_position[static_cast<size_t>(prior_position)]
          : none;
  auto final_posterior = Replay(BlockIndex(prior_index), prior_path, prior_answers, *prior_start);
  if (!final_posterior.ok()) return final_posterior.status();
  PosteriorStart start{std::move(prior_start->inherited), std::move(final_posterior).value()};
  for (const learner::Answer& a : prior_answers)
    start.inherited.push_back({a, &models_[static_cast<size_t>(prior_index)]});
  return start;
}

base::StatusOr<learner::Query> StudyLearner::SelectQuery(
    BlockIndex block, SeedPath path, QueryIndex query, const learner::Posterior& posterior) const {
  learner::Rng rng(SeedOf(path, kQueryStream, static_cast<std::uint64_t>(query.value())));
  thread_local learner::SelectionScratch scratch;  // per request thread
  return selectors_[block.at()]->SelectWithScratch(posterior, rng, scratch);
}

std::optional<std::pair<int, int>> StudyLearner::PlannedQuery(BlockIndex block, SeedPath path,
                                                              QueryIndex query) const {
  const Block& planned = protocol_.blocks[block.at()];
  if (planned.role != BlockRole::kLearning || planned.algorithm != Algorithm::kRandom)
    return std::nullopt;
  learner::Rng rng(SeedOf(path, kQueryStream, static_cast<std::uint64_t>(query.value())));
  const learner::Query random = learner::RandomQuery(set_, rng);
  return std::pair{random.p, random.q};
}

std::vector<std::pair<int, int>> StudyLearner::ValidationQueries(SeedPath path, int count) const {
  learner::Rng rng(
      learner::DeriveSeed(path.participant_seed,
                          {kValidationStream, static_cast<std::uint64_t>(path.position.value())}));
  std::set<std::pair<int, int>> seen;  // unordered pairs, so no query is asked twice
  std::vector<std::pair<int, int>> queries;
  while (static_cast<int>(queries.size()) < count) {
    const int p = rng.UniformInt(set_.size());
    const int q = rng.UniformInt(set_.size());
    if (p == q || !seen.insert(std::minmax(p, q)).second) continue;
    queries.emplace_back(p, q);
  }
  return queries;
}

int StudyLearner::LearnedOptimum(const learner::Posterior& posterior) const {
  return set_.Optimal(posterior.MeanW());
}

}  // namespace scalestudy::study
