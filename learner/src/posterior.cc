#include "learner/posterior.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace scalestudy::learner {

struct SamplerScratch::Buffers {
  // The answers in the form the likelihood needs: feature differences phi_P - phi_Q (the first K
  // rows of `differences`, which keeps its rows from call to call), in runs of answers with the
  // same feedback model (in the order each model first appears, the answers' order within a run:
  // with one model, the answers' own order).
  struct Answers {
    Matrix differences;
    std::vector<int> levels;
    struct Run {
      const FeedbackModel* model;
      Eigen::Index begin, size;
    };
    std::vector<Run> runs;
    std::vector<const FeedbackModel*> models;  // scratch
  };
  std::vector<ModelledAnswer> modelled;  // answers of the sampler's own model
  Answers data;
  Eigen::VectorXf w_float, rewards;
  Vector gaps;
  Eigen::ArrayXd psi;
  Vector w, proposal;  // the chain's point and its proposal
  // Resample-move: the previous samples' new log f and delta, their log weights, the particles.
  std::vector<double> log_f, deltas, log_weights;
  std::vector<PosteriorSample> particles;
  // The particles' walk: their points x = (u, alpha [, log sigma]) as columns, log f, the
  // population's mean and covariance (its Cholesky factor), a proposal.
  Matrix points;
  Vector mean, point, step;
  Matrix covariance;
  Eigen::LLT<Matrix> cholesky;
};

namespace {

using AnswerData = SamplerScratch::Buffers::Answers;

constexpr double kMinStep = 1e-4;
constexpr double kMaxStep = 1.0;

// Answers the buffers have room for from the first call: a block's queries and the blocks it
// continues from fit, so the buffers do not grow answer by answer.
constexpr Eigen::Index kAnswerCapacity = 64;

// Grows `v` to at least n entries (Eigen's resize reallocates at every new size): to
// kAnswerCapacity first, then doubling.
template <typename V>
void Reserve(V& v, Eigen::Index n) {
  if (v.size() < n) v.resize(std::max({n, 2 * v.size(), kAnswerCapacity}));
}

void Prepare(const TrajectorySet& set, std::span<const ModelledAnswer> answers, AnswerData& data) {
  data.models.clear();
  for (const ModelledAnswer& a : answers) {
    if (std::find(data.models.begin(), data.models.end(), a.model) == data.models.end())
      data.models.push_back(a.model);
  }
  const auto k = static_cast<Eigen::Index>(answers.size());
  if (data.differences.rows() < k || data.differences.cols() != set.dimension()) {
    data.differences.resize(std::max({k, 2 * data.differences.rows(), kAnswerCapacity}),
                            set.dimension());
  }
  data.levels.reserve(static_cast<size_t>(data.differences.rows()));
  data.levels.clear();
  data.runs.clear();
  Eigen::Index row = 0;
  for (const FeedbackModel* model : data.models) {
    const Eigen::Index begin = row;
    for (const ModelledAnswer& a : answers) {
      if (a.model != model) continue;
      data.differences.row(row++) = set.feature(a.answer.p) - set.feature(a.answer.q);
      data.levels.push_back(a.answer.level);
    }
    data.runs.push_back({model, begin, row - begin});
  }
}

// `answers`, each under `model`, into `out` (its capacity reused).
void WithModel(std::span<const Answer> answers, const FeedbackModel& model,
               std::vector<ModelledAnswer>& out) {
  out.clear();
  out.reserve(std::max(answers.size(), static_cast<size_t>(kAnswerCapacity)));
  for (const Answer& a : answers) out.push_back({a, &model});
}

}  // namespace

SamplerScratch::SamplerScratch() : buffers_(std::make_unique<Buffers>()) {}
SamplerScratch::~SamplerScratch() = default;
SamplerScratch::SamplerScratch(SamplerScratch&&) noexcept = default;
SamplerScratch& SamplerScratch::operator=(SamplerScratch&&) noexcept = default;

namespace {

// Evaluates the unnormalised log posterior at a point of the chain, in `buffers` (prepared for
// `data`'s answers). `sigma_prior` is null when sigma is fixed (log_sigma is then ignored).
// `features` are the set's centred features, single precision, column-major: for delta(w),
// which is invariant to shifting the features, phi * w is then d vectorised axpys over the N
// trajectories, and delta's relative error (~1e-7) is far below the tabulated likelihood's.
class ChainState {
 public:
  ChainState(const Eigen::MatrixXf& features, const AlphaPrior& prior,
             const SigmaPrior* sigma_prior, SamplerScratch::Buffers& buffers)
      : features_(features), prior_(prior), sigma_prior_(sigma_prior), b_(buffers) {
    const Eigen::Index k = static_cast<Eigen::Index>(b_.data.levels.size());
    if (b_.rewards.size() != features.rows()) b_.rewards.resize(features.rows());
    if (b_.w_float.size() != features.cols()) b_.w_float.resize(features.cols());
    Reserve(b_.gaps, k);
    Reserve(b_.psi, k);
    answers_ = k;
  }

  // Returns log f(w, alpha [, sigma] | D) up to a constant and sets *delta (0 outside the
  // prior's support, where f is 0); w must be a unit vector.
  double Evaluate(const Vector& w, double alpha, double log_sigma, double* delta) {
    const double log_prior =
        prior_.LogDensity(alpha) + (sigma_prior_ ? sigma_prior_->LogDensityOfLog(log_sigma) : 0.0);
    if (log_prior == -std::numeric_limits<double>::infinity()) {  // rejected whatever delta is
      *delta = 0.0;
      return log_prior;
    }
    b_.w_float = w.cast<float>();
    b_.rewards.noalias() = features_ * b_.w_float;
    *delta =
        static_cast<double>(b_.rewards.maxCoeff()) - static_cast<double>(b_.rewards.minCoeff());
    auto gaps = b_.gaps.head(answers_);
    auto psi = b_.psi.head(answers_);
    gaps.noalias() = b_.data.differences.topRows(answers_) * w;
    const double scale = alpha * *delta;
    if (scale > 1e-300) {  // eq. 7, vectorised
      psi = (gaps.array() * (1.0 / scale)).max(-1.0).min(1.0);
    } else {  // the degenerate limits (delta = 0, alpha * delta underflow)
      for (Eigen::Index k = 0; k < answers_; ++k) psi[k] = Psi(gaps[k], alpha, *delta);
    }
    // Eq. 19: the product over the answers, each run of answers under its own model's bins.
    double log_likelihood = 0.0;
    const double sigma = sigma_prior_ ? std::exp(log_sigma) : 0.0;
    for (const AnswerData::Run& run : b_.data.runs) {
      const std::span<const int> levels =
          std::span<const int>(b_.data.levels)
              .subspan(static_cast<size_t>(run.begin), static_cast<size_t>(run.size));
      log_likelihood += sigma_prior_ ? run.model->SumTabulatedLogProbability(
                                           levels, psi.segment(run.begin, run.size), sigma)
                                     : run.model->SumTabulatedLogProbability(
                                           levels, psi.segment(run.begin, run.size));
    }
    return log_likelihood + log_prior;
  }

 private:
  const Eigen::MatrixXf& features_;
  const AlphaPrior& prior_;
  const SigmaPrior* sigma_prior_;
  SamplerScratch::Buffers& b_;
  Eigen::Index answers_ = 0;
};

// One Metropolis-Hastings chain over (w, alpha [, log sigma]) targeting f(w, alpha | D) (eq. 19),
// its point in `w` and the scratch's other buffers. The phases of PosteriorSampler::SampleInto:
// a start, a burn-in that adapts the step, then the kept samples, one every `thinning` steps.
class Chain {
 public:
  Chain(ChainState& state, const SamplerOptions& options, const SigmaPrior* sigma_prior, Vector& w,
        Vector& proposal)
      : state_(state), options_(options), sigma_prior_(sigma_prior), w_(w), proposal_(proposal) {}

  // Starts at a previous posterior's sample (the paper's reuse of the previous chain); returns
  // its tuned step, clamped.
  double StartAt(const PosteriorSample& sample, double tuned_step, Rng& rng) {
    w_ = sample.w;
    w_.normalize();
    alpha_ = sample.alpha;
    if (sigma_prior_) {
      log_sigma_ = sample.sigma > 0.0
                       ? std::clamp(std::log(sample.sigma), std::log(sigma_prior_->min),
                                    std::log(sigma_prior_->max))
                       : sigma_prior_->SampleLog(rng);
    }
    return std::clamp(tuned_step, kMinStep, kMaxStep);
  }
  void StartAtPriorDraw(int dimension, const AlphaPrior& alpha_prior, Rng& rng) {
    w_ = rng.UnitVector(dimension);
    alpha_ = alpha_prior.Sample(rng);
    if (sigma_prior_) log_sigma_ = sigma_prior_->SampleLog(rng);
  }

  // burn_in steps, the step adapted after each random-walk one towards target_acceptance
  // (Robbins-Monro on log step, gain 1 / sqrt(1 + t)); returns the final step.
  double BurnIn(double step, Rng& rng) {
    log_p_ = state_.Evaluate(w_, alpha_, log_sigma_, &delta_);
    proposal_.resize(w_.size());
    double log_step = std::log(step);
    for (int t = 0; t < options_.burn_in; ++t) {
      const Move move = Step(step, rng);
      if (options_.adapt_step && !move.antipodal) {
        const double gain = 1.0 / std::sqrt(1.0 + t);
        log_step += gain * ((move.accepted ? 1.0 : 0.0) - options_.target_acceptance);
        log_step = std::clamp(log_step, std::log(kMinStep), std::log(kMaxStep));
        step = std::exp(log_step);
      }
    }
    return step;
  }

  // num_samples x thinning steps at a fixed step (so a valid MH chain), keeping the point after
  // every thinning-th into `samples` (num_samples of them); returns the acceptance rate.
  double Keep(double step, Rng& rng, std::vector<PosteriorSample>& samples) {
    int accepted = 0;
    for (PosteriorSample& s : samples) {
      for (int t = 0; t < options_.thinning; ++t) accepted += Step(step, rng).accepted;
      s.w = w_;
      s.alpha = alpha_;
      s.delta = delta_;
      s.log_posterior = log_p_;
      s.sigma = sigma_prior_ ? std::exp(log_sigma_) : 0.0;
    }
    return static_cast<double>(accepted) / (options_.num_samples * options_.thinning);
  }

 private:
  struct Move {
    bool accepted = false;
    bool antipodal = false;
  };

  // One step: with antipodal_probability (-w, alpha), else w' = normalise(w + step N(0, I)),
  // alpha' = alpha + step U(-1/2, 1/2) (and log sigma' = log sigma + step N(0, 1)); accepted
  // when log U < log f' - log f.
  Move Step(double step, Rng& rng) {
    Move move;
    move.antipodal = rng.Uniform() < options_.antipodal_probability;
    double proposal_alpha = alpha_;
    double proposal_log_sigma = log_sigma_;
    double norm = 1.0;
    if (move.antipodal) {
      proposal_ = -w_;
    } else {
      for (Eigen::Index i = 0; i < w_.size(); ++i) proposal_[i] = w_[i] + step * rng.Normal();
      norm = proposal_.norm();
      proposal_alpha = alpha_ + step * (rng.Uniform() - 0.5);
      if (sigma_prior_) proposal_log_sigma = log_sigma_ + step * rng.Normal();
    }
    const double log_u = std::log(1.0 - rng.Uniform());  // log U(0, 1]
    if (norm <= 1e-12) return move;
    proposal_ /= norm;
    double proposal_delta = 0.0;
    const double proposal_log_p =
        state_.Evaluate(proposal_, proposal_alpha, proposal_log_sigma, &proposal_delta);
    if (log_u < proposal_log_p - log_p_) {
      move.accepted = true;
      w_.swap(proposal_);
      alpha_ = proposal_alpha;
      log_sigma_ = proposal_log_sigma;
      delta_ = proposal_delta;
      log_p_ = proposal_log_p;
    }
    return move;
  }

  ChainState& state_;
  const SamplerOptions& options_;
  const SigmaPrior* sigma_prior_;
  Vector& w_;
  Vector& proposal_;
  double alpha_ = 0.0, log_sigma_ = 0.0, delta_ = 0.0, log_p_ = 0.0;
};

// The posterior without answers is the prior: `out`'s samples drawn from it exactly.
void DrawPrior(ChainState& state, const AlphaPrior& alpha_prior, const SigmaPrior* sigma_prior,
               int dimension, Rng& rng, Posterior& out) {
  for (PosteriorSample& s : out.samples) {
    s.w = rng.UnitVector(dimension);
    s.alpha = alpha_prior.Sample(rng);
    const double log_sigma = sigma_prior ? sigma_prior->SampleLog(rng) : 0.0;
    s.sigma = sigma_prior ? std::exp(log_sigma) : 0.0;
    s.log_posterior = state.Evaluate(s.w, s.alpha, log_sigma, &s.delta);
  }
  out.acceptance_rate = 1.0;
  out.method = SamplingMethod::kPriorDraws;
}

// The particles' move in resample-move: a random walk on x = (u, alpha [, log sigma]) with u in
// R^d, w = u / |u| and the prior u ~ N(0, I), under which w is uniform on the sphere (p(w)), and
// the likelihood depends on u only through w. A Gaussian random walk in x is symmetric, so its
// proposal may take the population's shape: x' = x + c L z, z ~ N(0, I), L L^T the particles'
// covariance, fixed within a sweep (adaptive SMC; Chopin 2002). With antipodal_probability the
// move proposes (-u, alpha) instead. |u| is independent of (w, alpha) under the target, so it
// is drawn afresh (chi with d degrees of freedom) when the walk starts: an exact Gibbs step.
class ParticleWalk {
 public:
  ParticleWalk(ChainState& state, const SamplerOptions& options, const SigmaPrior* sigma_prior,
               int dimension, SamplerScratch::Buffers& b)
      : state_(state), options_(options), sigma_prior_(sigma_prior), d_(dimension), b_(b) {}

  // Takes the points of b.particles (their log f and delta under the current answers).
  void Start(Rng& rng) {
    const auto m = static_cast<Eigen::Index>(b_.particles.size());
    b_.points.resize(dimensions(), m);
    b_.log_f.resize(static_cast<size_t>(m));
    b_.deltas.resize(static_cast<size_t>(m));
    for (Eigen::Index j = 0; j < m; ++j) {
      const PosteriorSample& s = b_.particles[static_cast<size_t>(j)];
      double chi_square = 0.0;
      for (int i = 0; i < d_; ++i) chi_square += Square(rng.Normal());
      b_.points.col(j).head(d_) = std::sqrt(chi_square) * s.w;
      b_.points(d_, j) = s.alpha;
      if (sigma_prior_) b_.points(d_ + 1, j) = std::log(s.sigma);
      b_.log_f[static_cast<size_t>(j)] = s.log_posterior;
      b_.deltas[static_cast<size_t>(j)] = s.delta;
    }
    b_.point.resize(dimensions());
    b_.step.resize(dimensions());
    b_.proposal.resize(d_);
  }

  // One step for every particle with proposal scale c; returns the acceptance rate of the
  // random-walk proposals (1 if there were none) and adds the accepted moves to *accepted.
  double Sweep(double c, Rng& rng, long* accepted) {
    Shape();
    const Matrix& lower = b_.cholesky.matrixLLT();  // L in its lower triangle
    int walks = 0, walks_accepted = 0;
    for (Eigen::Index j = 0; j < b_.points.cols(); ++j) {
      const bool antipodal = rng.Uniform() < options_.antipodal_probability;
      b_.point = b_.points.col(j);
      if (antipodal) {
        b_.point.head(d_) *= -1.0;
      } else {
        for (Eigen::Index i = 0; i < b_.step.size(); ++i) b_.step[i] = rng.Normal();
        for (Eigen::Index i = 0; i < b_.point.size(); ++i)  // x += c L z
          b_.point[i] += c * lower.row(i).head(i + 1).dot(b_.step.head(i + 1));
      }
      const double log_u = std::log(1.0 - rng.Uniform());  // log U(0, 1]
      const double norm = b_.point.head(d_).norm();
      if (norm <= 1e-12) continue;
      b_.proposal = b_.point.head(d_) / norm;
      double delta = 0.0;
      const double log_f =
          state_.Evaluate(b_.proposal, b_.point[d_], sigma_prior_ ? b_.point[d_ + 1] : 0.0, &delta);
      const double log_ratio = log_f - b_.log_f[static_cast<size_t>(j)] -
                               0.5 * (Square(norm) - b_.points.col(j).head(d_).squaredNorm());
      const bool accept = log_u < log_ratio;
      if (accept) {
        b_.points.col(j) = b_.point;
        b_.log_f[static_cast<size_t>(j)] = log_f;
        b_.deltas[static_cast<size_t>(j)] = delta;
        ++*accepted;
      }
      walks += !antipodal;
      walks_accepted += !antipodal && accept;
    }
    return walks > 0 ? static_cast<double>(walks_accepted) / walks : 1.0;
  }

  // The points back into b.particles.
  void Finish() {
    for (size_t j = 0; j < b_.particles.size(); ++j) {
      PosteriorSample& s = b_.particles[j];
      const auto col = static_cast<Eigen::Index>(j);
      s.w = b_.points.col(col).head(d_);
      s.w.normalize();
      s.alpha = b_.points(d_, col);
      s.sigma = sigma_prior_ ? std::exp(b_.points(d_ + 1, col)) : 0.0;
      s.log_posterior = b_.log_f[j];
      s.delta = b_.deltas[j];
    }
  }

  // The proposal's scale at the start: Roberts, Gelman and Gilks' 2.38 / sqrt(dimensions).
  double initial_scale() const { return 2.38 / std::sqrt(static_cast<double>(dimensions())); }

 private:
  static double Square(double x) { return x * x; }
  Eigen::Index dimensions() const { return d_ + 1 + (sigma_prior_ ? 1 : 0); }

  // b.cholesky := the Cholesky factor of the particles' covariance (a small ridge keeps it
  // positive definite when particles coincide; their diagonal alone if it is not).
  void Shape() {
    const double m = static_cast<double>(b_.points.cols());
    b_.mean = b_.points.rowwise().sum() / m;
    b_.covariance.noalias() = b_.points * b_.points.transpose();
    b_.covariance /= m;
    b_.covariance.noalias() -= b_.mean * b_.mean.transpose();
    b_.covariance.diagonal().array() += 1e-10 + 1e-6 * b_.covariance.diagonal().mean();
    b_.cholesky.compute(b_.covariance);
    if (b_.cholesky.info() != Eigen::Success) {
      b_.covariance = Matrix(b_.covariance.diagonal().asDiagonal());
      b_.cholesky.compute(b_.covariance);
    }
  }

  ChainState& state_;
  const SamplerOptions& options_;
  const SigmaPrior* sigma_prior_;
  const int d_;
  SamplerScratch::Buffers& b_;
};

// Resample-move from `previous`, a posterior over a prefix of the current answers (or the same
// ones) with the same priors, into `out`: importance weights f_new / f_old (each sample's stored
// log f), systematic resampling to num_samples, then move_sweeps sweeps of ParticleWalk, its
// scale adapted between sweeps towards target_acceptance. Returns false, having drawn no random
// number and written nothing to `out`, when the weights' effective size (sum w)^2 / sum w^2 is
// below min_effective_fraction of the previous samples' number. Keeps the chain's step size.
bool ResampleMove(ChainState& state, const SamplerOptions& options, const SigmaPrior* sigma_prior,
                  int dimension, const Posterior& previous, Rng& rng, SamplerScratch::Buffers& b,
                  Posterior& out) {
  const size_t n = previous.samples.size();
  b.log_f.resize(n);
  b.deltas.resize(n);
  std::vector<double>& weights = b.log_weights;
  weights.resize(n);
  double max_log_weight = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < n; ++i) {
    const PosteriorSample& s = previous.samples[i];
    if (!std::isfinite(s.log_posterior) || s.w.size() != dimension ||
        (sigma_prior && !(s.sigma > 0.0)))
      return false;
    b.log_f[i] = state.Evaluate(s.w, s.alpha, sigma_prior ? std::log(s.sigma) : 0.0, &b.deltas[i]);
    weights[i] = b.log_f[i] - s.log_posterior;
    max_log_weight = std::max(max_log_weight, weights[i]);
  }
  if (!std::isfinite(max_log_weight)) return false;
  double sum = 0.0, sum_squares = 0.0;
  for (double& w : weights) {
    w = std::exp(w - max_log_weight);
    sum += w;
    sum_squares += w * w;
  }
  if (sum * sum < options.min_effective_fraction * static_cast<double>(n) * sum_squares)
    return false;

  const auto m = static_cast<size_t>(options.num_samples);
  b.particles.resize(m);
  const double offset = rng.Uniform();
  double cumulative = weights[0];
  size_t i = 0;
  for (size_t j = 0; j < m; ++j) {
    const double position = (offset + static_cast<double>(j)) * sum / static_cast<double>(m);
    while (position >= cumulative && i + 1 < n) cumulative += weights[++i];
    b.particles[j] = previous.samples[i];
    b.particles[j].log_posterior = b.log_f[i];
    b.particles[j].delta = b.deltas[i];
  }

  ParticleWalk walk(state, options, sigma_prior, dimension, b);
  walk.Start(rng);
  double log_scale = std::log(walk.initial_scale());
  long accepted = 0;
  for (int sweep = 0; sweep < options.move_sweeps; ++sweep) {
    const double rate = walk.Sweep(std::exp(log_scale), rng, &accepted);
    if (options.adapt_step) log_scale += rate - options.target_acceptance;
  }
  walk.Finish();
  out.samples.swap(b.particles);
  out.acceptance_rate =
      static_cast<double>(accepted) / (static_cast<double>(m) * options.move_sweeps);
  out.step_size = previous.step_size;
  out.method = SamplingMethod::kResampleMove;
  return true;
}

}  // namespace

Vector Posterior::MeanW() const {
  Vector mean = Vector::Zero(samples.empty() ? 0 : samples[0].w.size());
  for (const auto& s : samples) mean += s.w;
  return samples.empty() ? mean : Vector(mean / static_cast<double>(samples.size()));
}

double Posterior::MeanAlpha() const {
  double sum = 0.0;
  for (const auto& s : samples) sum += s.alpha;
  return samples.empty() ? 0.0 : sum / static_cast<double>(samples.size());
}

Vector Posterior::StdDevW() const {
  const Vector mean = MeanW();
  Vector sum_squares = Vector::Zero(mean.size());
  for (const auto& s : samples) sum_squares += (s.w - mean).cwiseAbs2();
  if (samples.size() < 2) return Vector::Zero(mean.size());
  return (sum_squares / static_cast<double>(samples.size() - 1)).cwiseSqrt();
}

double Posterior::StdDevAlpha() const {
  if (samples.size() < 2) return 0.0;
  const double mean = MeanAlpha();
  double sum_squares = 0.0;
  for (const auto& s : samples) sum_squares += (s.alpha - mean) * (s.alpha - mean);
  return std::sqrt(sum_squares / static_cast<double>(samples.size() - 1));
}

double Posterior::MeanSigma() const {
  double sum = 0.0;
  for (const auto& s : samples) sum += s.sigma;
  return samples.empty() ? 0.0 : sum / static_cast<double>(samples.size());
}

double Posterior::StdDevSigma() const {
  if (samples.size() < 2) return 0.0;
  const double mean = MeanSigma();
  double sum_squares = 0.0;
  for (const auto& s : samples) sum_squares += (s.sigma - mean) * (s.sigma - mean);
  return std::sqrt(sum_squares / static_cast<double>(samples.size() - 1));
}

base::Status SamplerOptions::Validate() const {
  if (num_samples < 1) return base::Status::Error("num_samples must be at least 1");
  if (burn_in < 0) return base::Status::Error("burn_in must be non-negative");
  if (thinning < 1) return base::Status::Error("thinning must be at least 1");
  if (!(step_size > 0.0 && step_size <= kMaxStep)) {
    return base::Status::Error("step_size must be in (0, 1]");
  }
  if (!(target_acceptance > 0.0 && target_acceptance < 1.0)) {
    return base::Status::Error("target_acceptance must be in (0, 1)");
  }
  if (!(antipodal_probability >= 0.0 && antipodal_probability < 1.0)) {
    return base::Status::Error("antipodal_probability must be in [0, 1)");
  }
  if (move_sweeps < 0) return base::Status::Error("move_sweeps must be non-negative");
  if (!(min_effective_fraction >= 0.0 && min_effective_fraction <= 1.0)) {
    return base::Status::Error("min_effective_fraction must be in [0, 1]");
  }
  return base::Status::Ok();
}

PosteriorSampler::PosteriorSampler(const TrajectorySet& set, const FeedbackModel& model,
                                   const AlphaPrior& alpha_prior, SamplerOptions options)
    : set_(set),
      model_(model),
      alpha_prior_(alpha_prior),
      options_(options),
      centred_features_(
          (set.features().rowwise() - set.features().colwise().mean()).cast<float>()) {}

double PosteriorSampler::LogPosterior(std::span<const Answer> answers, const Vector& w,
                                      double alpha, double sigma) const {
  std::vector<ModelledAnswer> modelled;
  WithModel(answers, model_, modelled);
  return LogPosterior(modelled, w, alpha, sigma);
}

double PosteriorSampler::LogPosterior(std::span<const ModelledAnswer> answers, const Vector& w,
                                      double alpha, double sigma) const {
  SamplerScratch scratch;
  Prepare(set_, answers, scratch.buffers_->data);
  const SigmaPrior* sigma_prior = model_.learns_sigma() ? &model_.sigma_prior() : nullptr;
  ChainState state(centred_features_, alpha_prior_, sigma_prior, *scratch.buffers_);
  double delta = 0.0;
  return state.Evaluate(w.normalized(), alpha, sigma_prior ? std::log(sigma) : 0.0, &delta);
}

base::StatusOr<Posterior> PosteriorSampler::Sample(std::span<const Answer> answers, Rng& rng,
                                                   const Posterior* warm_start) const {
  std::vector<ModelledAnswer> modelled;
  WithModel(answers, model_, modelled);
  return Sample(modelled, rng, warm_start);
}

base::StatusOr<Posterior> PosteriorSampler::Sample(std::span<const ModelledAnswer> answers,
                                                   Rng& rng, const Posterior* warm_start) const {
  SamplerScratch scratch;
  Posterior posterior;
  if (base::Status s = SampleInto(answers, rng, warm_start, posterior, scratch); !s.ok()) return s;
  return posterior;
}

base::Status PosteriorSampler::SampleInto(std::span<const Answer> answers, Rng& rng,
                                          const Posterior* warm_start, Posterior& out,
                                          SamplerScratch& scratch) const {
  std::vector<ModelledAnswer>& modelled = scratch.buffers_->modelled;
  WithModel(answers, model_, modelled);
  return SampleInto(modelled, rng, warm_start, out, scratch);
}

base::Status PosteriorSampler::CheckAnswers(std::span<const ModelledAnswer> answers) const {
  for (size_t k = 0; k < answers.size(); ++k) {
    const Answer& a = answers[k].answer;
    auto where = [k] { return "answers[" + std::to_string(k) + "]"; };
    if (answers[k].model == nullptr) return base::Status::Error(where() + ": no feedback model");
    if (a.p < 0 || a.p >= set_.size() || a.q < 0 || a.q >= set_.size()) {
      return base::Status::Error(where() + ": trajectory index out of range [0, " +
                                 std::to_string(set_.size()) + ")");
    }
    if (a.p == a.q) return base::Status::Error(where() + ": p and q must be distinct trajectories");
    if (a.level < 0 || a.level >= answers[k].model->num_levels()) {
      return base::Status::Error(where() + ": level out of range [0, " +
                                 std::to_string(answers[k].model->num_levels()) + ")");
    }
    if (answers[k].model->learns_sigma() != model_.learns_sigma() ||
        (model_.learns_sigma() && !(answers[k].model->sigma_prior() == model_.sigma_prior()))) {
      return base::Status::Error(
          where() + (model_.learns_sigma() ? ": its model must learn sigma with the same prior"
                                           : ": its model learns sigma, the sampler's does not"));
    }
  }
  return base::Status::Ok();
}

base::Status PosteriorSampler::SampleInto(std::span<const ModelledAnswer> answers, Rng& rng,
                                          const Posterior* warm_start, Posterior& out,
                                          SamplerScratch& scratch) const {
  if (base::Status status = options_.Validate(); !status.ok()) return status;
  if (base::Status status = CheckAnswers(answers); !status.ok()) return status;
  const SigmaPrior* sigma_prior = model_.learns_sigma() ? &model_.sigma_prior() : nullptr;
  SamplerScratch::Buffers& b = *scratch.buffers_;
  Prepare(set_, answers, b.data);
  ChainState state(centred_features_, alpha_prior_, sigma_prior, b);
  Chain chain(state, options_, sigma_prior, b.w, b.proposal);
  // Read before `out`, which may be the warm start, is written.
  const bool warm = warm_start != nullptr && !warm_start->samples.empty() &&
                    warm_start->samples.back().w.size() == set_.dimension();
  if (!answers.empty() && warm && options_.move_sweeps > 0 &&
      ResampleMove(state, options_, sigma_prior, set_.dimension(), *warm_start, rng, b, out)) {
    return base::Status::Ok();
  }
  const double warm_step = warm_start ? warm_start->step_size : options_.step_size;
  double step = options_.step_size;
  if (!answers.empty() && warm) step = chain.StartAt(warm_start->samples.back(), warm_step, rng);
  out.samples.resize(static_cast<size_t>(options_.num_samples));
  if (answers.empty()) {  // the posterior is the prior: draw it exactly
    DrawPrior(state, alpha_prior_, sigma_prior, set_.dimension(), rng, out);
    out.step_size = warm_step;
    return base::Status::Ok();
  }
  if (!warm) chain.StartAtPriorDraw(set_.dimension(), alpha_prior_, rng);
  step = chain.BurnIn(step, rng);
  out.acceptance_rate = chain.Keep(step, rng, out.samples);
  out.step_size = step;
  out.method = SamplingMethod::kChain;
  return base::Status::Ok();
}

}  // namespace scalestudy::learner
