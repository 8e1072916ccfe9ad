#include "learner/query_selection.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "information_gain_kernel.h"

namespace scalestudy::learner {

struct SelectionScratch::Buffers {
  // The kernel of the selector numbered `kernel_owner` (numbers are never reused, so a kernel of
  // a selector gone, whose set's address a new one may have, is never taken for the new one's).
  std::unique_ptr<internal::InformationGainKernel> kernel;
  std::uint64_t kernel_owner = 0;
  // The pairs scored first: candidates with their variances, then their lexicographic indices.
  std::vector<std::pair<double, int>> leaders;
  std::vector<int> first;
};

SelectionScratch::SelectionScratch() : buffers_(std::make_unique<Buffers>()) {}
SelectionScratch::~SelectionScratch() = default;
SelectionScratch::SelectionScratch(SelectionScratch&&) noexcept = default;
SelectionScratch& SelectionScratch::operator=(SelectionScratch&&) noexcept = default;

namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

bool Better(double score, int p, int q, const Query& best) {
  if (score != best.score) return score > best.score;
  return std::minmax(p, q) < std::minmax(best.p, best.q);
}

class InformationGainSelector final : public QuerySelector {
 public:
  InformationGainSelector(const TrajectorySet& set, const FeedbackModel& model,
                          std::optional<std::vector<std::pair<int, int>>> candidates)
      : set_(set), model_(model), candidates_(std::move(candidates)) {}

  base::StatusOr<Query> Select(const Posterior& posterior, Rng& rng) const override {
    SelectionScratch scratch;
    return SelectWithScratch(posterior, rng, scratch);
  }

  base::StatusOr<Query> SelectWithScratch(const Posterior& posterior, Rng& /*rng*/,
                                          SelectionScratch& scratch) const override {
    if (posterior.samples.empty()) return base::Status::Error("the posterior has no samples");
    SelectionScratch::Buffers& buffers = BuffersOf(scratch);
    if (!buffers.kernel || buffers.kernel_owner != id_) {
      buffers.kernel = std::make_unique<internal::InformationGainKernel>(set_, model_);
      buffers.kernel_owner = id_;
    }
    internal::InformationGainKernel& kernel = *buffers.kernel;
    kernel.Reset(posterior);
    return candidates_ ? BestCandidate(kernel) : BestPair(kernel, buffers);
  }

 private:
  // The best of the candidate pairs by eq. 13 (ties: the first).
  base::StatusOr<Query> BestCandidate(internal::InformationGainKernel& kernel) const {
    if (candidates_->empty()) return base::Status::Error("candidates: the list of pairs is empty");
    Query best{0, 1, kNegInf};
    for (size_t c = 0; c < candidates_->size(); ++c) {
      const auto [p, q] = (*candidates_)[c];
      if (p < 0 || q < 0 || p >= set_.size() || q >= set_.size() || p == q) {
        return base::Status::Error("candidates[" + std::to_string(c) +
                                   "]: needs two distinct trajectory indices in [0, " +
                                   std::to_string(set_.size()) + ")");
      }
      const double score = kernel.Score(p, q);
      if (Better(score, p, q, best)) best = {p, q, score};
    }
    return best;
  }

  // The best of all pairs by eq. 13: branch and bound, with the same result as scoring every
  // pair. mu is a function of y = psi + nu, nu ~ N(0, sigma_m^2), so by data processing and the
  // Gaussian channel's maximum entropy, I(mu; m) <= I(y; m) = h(y) - h(y | m)
  //   <= 1/2 log2(2 pi e (Var_m(psi_m) + E[sigma_m^2])) - E[1/2 log2(2 pi e sigma_m^2)]
  //   = 1/2 log2((Var_m(psi_m) + S) / G), S = E[sigma_m^2], G = exp(E[log sigma_m^2])
  // (with a fixed sigma, S = G = sigma^2: 1/2 log2(1 + Var / sigma^2)).
  // Var(psi) is bounded in turn by the kernel's O(d) BoundRow, which is checked first.
  // The pairs with the largest bounds are scored first; then every pair whose bounds are not
  // below the best score (minus a margin for the table's and single precision's error, above
  // both) is scored in lexicographic order, so ties still go to the smallest pair.
  Query BestPair(internal::InformationGainKernel& kernel,
                 SelectionScratch::Buffers& buffers) const {
    Query best{0, 1, kNegInf};
    const double margin = 2.0 * kernel.score_error();  // bits
    const int n = set_.size();
    const double mean_sigma2 = kernel.mean_sigma2();
    const double geometric_sigma2 = kernel.geometric_mean_sigma2();
    // bound + margin < best  <=>  Var(psi) < G 2^(2 (best - margin)) - S: compared on
    // variances, so no logarithm per pair.
    auto variance_needed = [&](double best_score) {
      return best_score - margin <= 0.0
                 ? -1.0
                 : geometric_sigma2 * std::expm1(2.0 * (best_score - margin) * std::log(2.0)) +
                       (geometric_sigma2 - mean_sigma2);
    };
    std::vector<int>& first = ScoreFirst(kernel, buffers, &best);
    double threshold = variance_needed(best.score);
    size_t index = 0;
    auto next_first = first.begin();  // `first` is sorted
    const std::vector<double>& bounds = kernel.row_bounds();
    for (int p = 0; p < n; ++p) {
      kernel.BoundRow(p);
      for (int q = p + 1; q < n; ++q, ++index) {
        if (next_first != first.end() && *next_first == static_cast<int>(index)) {
          ++next_first;
          continue;
        }
        if (bounds[q] < threshold || kernel.PsiVariance(p, q) < threshold) continue;
        const double score = kernel.Score(p, q);
        if (Better(score, p, q, best)) {
          best = {p, q, score};
          threshold = variance_needed(best.score);
        }
      }
    }
    return best;
  }

  static std::uint64_t NextId() {
    static std::atomic<std::uint64_t> next{1};
    return next.fetch_add(1);
  }

  // Scores the kFirst pairs of largest PsiVariance among each row's pair of largest bound (for
  // each p, the q > p of largest BoundRow), to find a good best quickly; returns their
  // lexicographic indices, sorted (in the buffers).
  std::vector<int>& ScoreFirst(internal::InformationGainKernel& kernel,
                               SelectionScratch::Buffers& buffers, Query* best) const {
    constexpr size_t kFirst = 32;
    const int n = set_.size();
    std::vector<std::pair<double, int>>& leaders = buffers.leaders;
    leaders.clear();
    const std::vector<double>& bounds = kernel.row_bounds();
    int row_start = 0;  // the lexicographic index of (p, p + 1)
    for (int p = 0; p + 1 < n; ++p) {
      kernel.BoundRow(p);
      const auto largest = std::max_element(bounds.begin() + p + 1, bounds.begin() + n);
      const int q = static_cast<int>(largest - bounds.begin());
      leaders.push_back({kernel.PsiVariance(p, q), row_start + (q - p - 1)});
      row_start += n - p - 1;
    }
    auto larger = [](const std::pair<double, int>& a, const std::pair<double, int>& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    };
    const size_t count = std::min(kFirst, leaders.size());
    std::partial_sort(leaders.begin(), leaders.begin() + static_cast<std::ptrdiff_t>(count),
                      leaders.end(), larger);
    std::vector<int>& first = buffers.first;
    first.clear();
    for (size_t k = 0; k < count; ++k) {
      const auto [p, q] = PairOf(leaders[k].second);
      const double score = kernel.Score(p, q);
      if (Better(score, p, q, *best)) *best = {p, q, score};
      first.push_back(leaders[k].second);
    }
    std::sort(first.begin(), first.end());
    return first;
  }

  // The pair of a lexicographic index over p < q.
  std::pair<int, int> PairOf(int index) const {
    int p = 0;
    for (int row = set_.size() - 1; index >= row; --row) index -= row, ++p;
    return {p, p + 1 + index};
  }

  const TrajectorySet& set_;
  const FeedbackModel& model_;
  std::optional<std::vector<std::pair<int, int>>> candidates_;
  const std::uint64_t id_ = NextId();
};

// Eq. 14 over pairs (i, j) of posterior samples: maximise
//   f(w_i, alpha_i | D) f(w_j, alpha_j | D) (R(w_i, w_j) + R(w_j, w_i)),
// R(w, w') = phi(rho(w')) . w' - phi(rho(w)) . w' (eq. 3), and query (rho(w_i), rho(w_j)).
// Only pairs with distinct optima are eligible (others have zero regret). In log space, since
// the unnormalised densities underflow after a few answers. The reported score is the objective
// with the densities divided by the largest sample density.
class MaxRegretSelector final : public QuerySelector {
 public:
  explicit MaxRegretSelector(const TrajectorySet& set) : set_(set) {}

  base::StatusOr<Query> Select(const Posterior& posterior, Rng& /*rng*/) const override {
    const int m_count = static_cast<int>(posterior.samples.size());
    if (m_count == 0) return base::Status::Error("the posterior has no samples");
    Eigen::MatrixXd weights(set_.dimension(), m_count);
    double max_log_density = kNegInf;
    for (int m = 0; m < m_count; ++m) {
      weights.col(m) = posterior.samples[m].w;
      max_log_density = std::max(max_log_density, posterior.samples[m].log_posterior);
    }
    const Eigen::MatrixXd rewards = set_.features() * weights;  // N x M
    std::vector<int> optimum(m_count);
    for (int m = 0; m < m_count; ++m) {
      Eigen::Index best = 0;
      rewards.col(m).maxCoeff(&best);
      optimum[m] = static_cast<int>(best);
    }
    Query best{0, 1, kNegInf};
    double best_log_objective = kNegInf;
    for (int i = 0; i < m_count; ++i) {
      for (int j = i + 1; j < m_count; ++j) {
        const int p = optimum[i];
        const int q = optimum[j];
        if (p == q) continue;
        const double regret_sum = (rewards(q, j) - rewards(p, j)) + (rewards(p, i) - rewards(q, i));
        if (!(regret_sum > 0.0)) continue;
        const double log_objective = posterior.samples[i].log_posterior +
                                     posterior.samples[j].log_posterior + std::log(regret_sum);
        const auto [lo, hi] = std::minmax(p, q);
        if (log_objective > best_log_objective || (log_objective == best_log_objective &&
                                                   std::pair(lo, hi) < std::pair(best.p, best.q))) {
          best_log_objective = log_objective;
          best = {lo, hi, std::exp(log_objective - 2.0 * max_log_density)};
        }
      }
    }
    if (best_log_objective > kNegInf) return best;
    // Every sample has the same optimum: pair it with the runner-up under the posterior-mean
    // reward, so the query is still two distinct trajectories.
    const int p = optimum[0];
    const Eigen::VectorXd mean_rewards = rewards.rowwise().mean();
    int q = -1;
    for (int k = 0; k < set_.size(); ++k) {
      if (k != p && (q < 0 || mean_rewards[k] > mean_rewards[q])) q = k;
    }
    const auto [lo, hi] = std::minmax(p, q);
    return Query{lo, hi, 0.0};
  }

 private:
  const TrajectorySet& set_;
};

class RandomSelector final : public QuerySelector {
 public:
  explicit RandomSelector(const TrajectorySet& set) : set_(set) {}

  base::StatusOr<Query> Select(const Posterior& /*posterior*/, Rng& rng) const override {
    return RandomQuery(set_, rng);
  }

 private:
  const TrajectorySet& set_;
};

}  // namespace

Query RandomQuery(const TrajectorySet& set, Rng& rng) {
  const int p = rng.UniformInt(set.size());
  int q = rng.UniformInt(set.size() - 1);
  if (q >= p) ++q;
  return Query{p, q, 0.0};
}

std::string ToString(QueryStrategy strategy) {
  switch (strategy) {
    case QueryStrategy::kInformationGain:
      return "information";
    case QueryStrategy::kMaxRegret:
      return "regret";
    case QueryStrategy::kRandom:
      return "random";
  }
  return "unknown";
}

base::StatusOr<QueryStrategy> ParseQueryStrategy(std::string_view name) {
  if (name == "information") return QueryStrategy::kInformationGain;
  if (name == "regret") return QueryStrategy::kMaxRegret;
  if (name == "random") return QueryStrategy::kRandom;
  return base::Status::Error("unknown query strategy '" + std::string(name) +
                             "' (expected information, regret or random)");
}

std::unique_ptr<QuerySelector> CreateQuerySelector(
    QueryStrategy strategy, const TrajectorySet& set, const FeedbackModel& model,
    std::optional<std::vector<std::pair<int, int>>> candidates) {
  switch (strategy) {
    case QueryStrategy::kInformationGain:
      return std::make_unique<InformationGainSelector>(set, model, std::move(candidates));
    case QueryStrategy::kMaxRegret:
      return std::make_unique<MaxRegretSelector>(set);
    case QueryStrategy::kRandom:
      return std::make_unique<RandomSelector>(set);
  }
  return nullptr;
}

double InformationGain(const TrajectorySet& set, const FeedbackModel& model,
                       const Posterior& posterior, int p, int q) {
  if (posterior.samples.empty()) return 0.0;
  internal::InformationGainKernel kernel(set, model, posterior);
  return kernel.Score(p, q);
}

}  // namespace scalestudy::learner
