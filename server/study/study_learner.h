// The learner as a study uses it: one feedback model per block, the posterior sampler and the
// query selectors, with every random draw seeded from the block's SeedPath (participant seed,
// block position) and the draw's count,
// so replaying a participant's stored answers after a restart gives the same posterior and the
// same queries, bit for bit.
#ifndef SERVER_STUDY_STUDY_LEARNER_H_
#define SERVER_STUDY_STUDY_LEARNER_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "learner/alpha_prior.h"
#include "learner/answer.h"
#include "learner/feedback_model.h"
#include "learner/posterior.h"
#include "learner/query_selection.h"
#include "learner/trajectory_set.h"
#include "study/block_indices.h"
#include "study/protocol.h"

namespace scalestudy::study {

// The learner's strategy for a protocol's algorithm (the same words: vocabulary.h).
learner::QueryStrategy ToQueryStrategy(Algorithm algorithm);

// Where a learning block's posterior starts: the prior, or for a block with "prior" (protocol.h)
// that block's final posterior together with the answers it holds (the prior block's own and
// those it inherited in turn, each under its block's model).
struct PosteriorStart {
  std::vector<learner::ModelledAnswer> inherited;
  std::optional<learner::Posterior> posterior;  // after `inherited`; unset: the prior
};

class StudyLearner {
 public:
  // Holds references to `protocol` and `set`, which must outlive it. Thread-safe.
  static base::StatusOr<std::unique_ptr<StudyLearner>> Create(const Protocol& protocol,
                                                              const learner::TrajectorySet& set);

  const learner::TrajectorySet& set() const { return set_; }
  // The model of block `block`: its slider scale and the protocol's sigma, fixed or learned.
  const learner::FeedbackModel& model(BlockIndex block) const { return models_[block.at()]; }

  // The posterior after `answers` (eq. 19), the block's answers in order, and the `inherited`
  // ones of its start (each under its own block's model). `previous` is the posterior after all
  // but the last answer (the paper's warm start); null only when `answers` is empty. Seeded by
  // (path, answers.size()).
  base::StatusOr<learner::Posterior> Update(
      BlockIndex block, SeedPath path, std::span<const learner::Answer> answers,
      const learner::Posterior* previous,
      std::span<const learner::ModelledAnswer> inherited = {}) const;

  // The posterior after `answers` from `start` (default: the prior), by the same steps as the
  // original run.
  base::StatusOr<learner::Posterior> Replay(BlockIndex block, SeedPath path,
                                            std::span<const learner::Answer> answers,
                                            const PosteriorStart& start = {}) const;

  // The start of the block at `path.position` of `block_order` (the protocol's block indices):
  // its prior block's final posterior (replayed from `answers_by_position`, the learning answers
  // of every position), recursively; the prior for a block without "prior". An error when the
  // prior block is not earlier in the order.
  base::StatusOr<PosteriorStart> StartOf(
      std::span<const int> block_order, SeedPath path,
      const std::vector<std::vector<learner::Answer>>& answers_by_position) const;

  // Query `query` of a learning block by the block's algorithm (eq. 13, eq. 14 or random),
  // seeded by (path, query).
  base::StatusOr<learner::Query> SelectQuery(BlockIndex block, SeedPath path, QueryIndex query,
                                             const learner::Posterior& posterior) const;

  // The query SelectQuery will choose, when the block's algorithm does not look at the answers
  // (random): the page can load its videos while the question before it is shown. nullopt for
  // the adaptive algorithms.
  std::optional<std::pair<int, int>> PlannedQuery(BlockIndex block, SeedPath path,
                                                  QueryIndex query) const;

  // The `count` queries of a validation block: distinct random pairs, fixed by `path`. `count`
  // must be at most N (N - 1) / 2.
  std::vector<std::pair<int, int>> ValidationQueries(SeedPath path, int count) const;

  // The trajectory optimal under the posterior: argmax_i E[w | D] . phi_i, the maximiser of the
  // expected reward (rewards are linear in w).
  int LearnedOptimum(const learner::Posterior& posterior) const;

 private:
  StudyLearner(const Protocol& protocol, const learner::TrajectorySet& set)
      : protocol_(protocol), set_(set) {}

  const Protocol& protocol_;
  const learner::TrajectorySet& set_;
  learner::UniformAlphaPrior alpha_prior_;
  std::vector<learner::FeedbackModel> models_;                      // per block index
  std::vector<std::unique_ptr<learner::QuerySelector>> selectors_;  // per block index
  std::vector<learner::PosteriorSampler> samplers_;                 // per block index
};

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STUDY_LEARNER_H_
