#include "learner/posterior.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace learner {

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

  // Returns log f(w, alpha [, sigma] | D) up to a constant and sets *delta; w must be a unit
  // vector.
  double Evaluate(const Vector& w, double alpha, double log_sigma, double* delta) {
    const double log_prior =
        prior_.LogDensity(alpha) + (sigma_prior_ ? sigma_prior_->LogDensityOfLog(log_sigma) : 0.0);
    b_.w_float = w.cast<float>();
    b_.rewards.noalias() = features_ * b_.w_float;
    *delta =
        static_cast<double>(b_.rewards.maxCoeff()) - static_cast<double>(b_.rewards.minCoeff());
    if (log_prior == -std::numeric_limits<double>::infinity()) return log_prior;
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
  const int d = set_.dimension();
  SamplerScratch::Buffers& b = *scratch.buffers_;
  Prepare(set_, answers, b.data);
  ChainState state(centred_features_, alpha_prior_, sigma_prior, b);
  // Where the chain starts: the warm start's last sample with its tuned step (read before `out`,
  // which may be the warm start, is written), or a draw from the prior.
  const bool warm = warm_start != nullptr && !warm_start->samples.empty() &&
                    warm_start->samples.back().w.size() == d;
  double step = options_.step_size;
  const double warm_step = warm_start ? warm_start->step_size : options_.step_size;
  Vector& w = b.w;
  double alpha = 0.0, log_sigma = 0.0;
  if (!answers.empty() && warm) {
    w = warm_start->samples.back().w;
    w.normalize();
    alpha = warm_start->samples.back().alpha;
    step = std::clamp(warm_start->step_size, kMinStep, kMaxStep);
    if (sigma_prior) {
      const double last = warm_start->samples.back().sigma;
      log_sigma = last > 0.0 ? std::clamp(std::log(last), std::log(sigma_prior->min),
                                          std::log(sigma_prior->max))
                             : sigma_prior->SampleLog(rng);
    }
  }
  out.samples.resize(static_cast<size_t>(options_.num_samples));

  if (answers.empty()) {  // the posterior is the prior: draw it exactly
    for (PosteriorSample& s : out.samples) {
      s.w = rng.UnitVector(d);
      s.alpha = alpha_prior_.Sample(rng);
      const double sample_log_sigma = sigma_prior ? sigma_prior->SampleLog(rng) : 0.0;
      s.sigma = sigma_prior ? std::exp(sample_log_sigma) : 0.0;
      s.log_posterior = state.Evaluate(s.w, s.alpha, sample_log_sigma, &s.delta);
    }
    out.acceptance_rate = 1.0;
    out.step_size = warm_step;
    return base::Status::Ok();
  }
  if (!warm) {
    w = rng.UnitVector(d);
    alpha = alpha_prior_.Sample(rng);
    if (sigma_prior) log_sigma = sigma_prior->SampleLog(rng);
  }
  double delta = 0.0;
  double log_p = state.Evaluate(w, alpha, log_sigma, &delta);

  Vector& proposal = b.proposal;
  proposal.resize(d);
  const int total_steps = options_.burn_in + options_.num_samples * options_.thinning;
  int accepted_after_burn_in = 0, kept = 0;
  double log_step = std::log(step);
  for (int t = 0; t < total_steps; ++t) {
    const bool antipodal = rng.Uniform() < options_.antipodal_probability;
    double proposal_alpha = alpha;
    double proposal_log_sigma = log_sigma;
    double norm = 1.0;
    if (antipodal) {
      proposal = -w;
    } else {
      for (int i = 0; i < d; ++i) proposal[i] = w[i] + step * rng.Normal();
      norm = proposal.norm();
      proposal_alpha = alpha + step * (rng.Uniform() - 0.5);
      if (sigma_prior) proposal_log_sigma = log_sigma + step * rng.Normal();
    }
    const double log_u = std::log(1.0 - rng.Uniform());  // log U(0, 1]
    bool accept = false;
    if (norm > 1e-12) {
      proposal /= norm;
      double proposal_delta = 0.0;
      const double proposal_log_p =
          state.Evaluate(proposal, proposal_alpha, proposal_log_sigma, &proposal_delta);
      if (log_u < proposal_log_p - log_p) {
        accept = true;
        w.swap(proposal);
        alpha = proposal_alpha;
        log_sigma = proposal_log_sigma;
        delta = proposal_delta;
        log_p = proposal_log_p;
      }
    }
    if (t < options_.burn_in) {
      if (options_.adapt_step && !antipodal) {
        const double gain = 1.0 / std::sqrt(1.0 + t);
        log_step += gain * ((accept ? 1.0 : 0.0) - options_.target_acceptance);
        log_step = std::clamp(log_step, std::log(kMinStep), std::log(kMaxStep));
        step = std::exp(log_step);
      }
      continue;
    }
    if (accept) ++accepted_after_burn_in;
    if ((t - options_.burn_in + 1) % options_.thinning == 0) {
      PosteriorSample& s = out.samples[static_cast<size_t>(kept++)];
      s.w = w;
      s.alpha = alpha;
      s.delta = delta;
      s.log_posterior = log_p;
      s.sigma = sigma_prior ? std::exp(log_sigma) : 0.0;
    }
  }
  out.acceptance_rate =
      static_cast<double>(accepted_after_burn_in) / (total_steps - options_.burn_in);
  out.step_size = step;
  return base::Status::Ok();
}

}  // namespace learner
