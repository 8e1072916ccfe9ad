// Choosing the next query (P, Q) from a trajectory set given the current posterior
// (paper section 4.2).
#ifndef LEARNER_QUERY_SELECTION_H_
#define LEARNER_QUERY_SELECTION_H_

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "base/status.h"
#include "learner/feedback_model.h"
#include "learner/posterior.h"
#include "learner/rng.h"
#include "learner/trajectory_set.h"

namespace scalestudy::learner {

enum class QueryStrategy {
  kInformationGain,  // eq. 13 (estimated as in eq. 16 over the posterior samples)
  kMaxRegret,        // eq. 14 over pairs of posterior samples
  kRandom,           // a uniformly random pair of distinct trajectories
};

// "information", "regret", "random".
std::string ToString(QueryStrategy strategy);
base::StatusOr<QueryStrategy> ParseQueryStrategy(std::string_view name);

// A query: trajectories p != q (indices into the set; p is shown first, as "A") and the score
// the strategy gave it (information gain in bits; max-regret objective; 0 for random).
struct Query {
  int p = 0;
  int q = 1;
  double score = 0.0;
};

// What an information-gain selection reuses from one call to the next (its kernel's buffers, the
// pairs' bounds): with one per thread, SelectWithScratch allocates nothing once they have grown.
// Not thread-safe.
class SelectionScratch {
 public:
  SelectionScratch();
  ~SelectionScratch();
  SelectionScratch(SelectionScratch&&) noexcept;
  SelectionScratch& operator=(SelectionScratch&&) noexcept;
  struct Buffers;  // defined where the selectors are

 private:
  friend class QuerySelector;
  std::unique_ptr<Buffers> buffers_;
};

// One interface for the three strategies. Implementations hold references to the set and the
// model (they must outlive the selector), are immutable and thread-safe.
class QuerySelector {
 public:
  virtual ~QuerySelector() = default;
  // The best query under `posterior` (which must have at least one sample). Deterministic for
  // a given posterior and Rng state; ties go to the lexicographically smallest (p, q).
  virtual base::StatusOr<Query> Select(const Posterior& posterior, Rng& rng) const = 0;
  // The same query with `scratch`'s buffers: the server's path. Information gain allocates
  // nothing once they have grown; the other strategies do not use them.
  virtual base::StatusOr<Query> SelectWithScratch(const Posterior& posterior, Rng& rng,
                                                  SelectionScratch& /*scratch*/) const {
    return Select(posterior, rng);
  }

 protected:
  static SelectionScratch::Buffers& BuffersOf(SelectionScratch& scratch) {
    return *scratch.buffers_;
  }
};

// `candidates`, for information gain only: the pairs to score (each p != q); by default all
// N (N - 1) / 2 unordered pairs of distinct trajectories.
std::unique_ptr<QuerySelector> CreateQuerySelector(
    QueryStrategy strategy, const TrajectorySet& set, const FeedbackModel& model,
    std::optional<std::vector<std::pair<int, int>>> candidates = std::nullopt);

// The kRandom strategy's choice: a uniformly random pair of distinct trajectories. It does not
// depend on any answer, so a query it will choose is known before the answers before it are.
Query RandomQuery(const TrajectorySet& set, Rng& rng);

// Information gain of one query (eq. 16) under the posterior samples, in bits, with the
// tabulated model: I(mu; (w, alpha)) = H(mean_m P(. | psi_m)) - mean_m H(P(. | psi_m)).
// Always in [0, log2(levels)]; 0 for a posterior without samples.
double InformationGain(const TrajectorySet& set, const FeedbackModel& model,
                       const Posterior& posterior, int p, int q);

}  // namespace scalestudy::learner

#endif  // LEARNER_QUERY_SELECTION_H_
