// Posterior over (w, alpha) given scale answers (paper eq. 19), possibly of several feedback
// kinds, sampled by Metropolis-Hastings; over (w, alpha, sigma) when the model learns sigma.
#ifndef LEARNER_POSTERIOR_H_
#define LEARNER_POSTERIOR_H_

#include <memory>
#include <span>
#include <vector>

#include "base/status.h"
#include "learner/alpha_prior.h"
#include "learner/answer.h"
#include "learner/feedback_model.h"
#include "learner/rng.h"
#include "learner/trajectory_set.h"
#include "learner/types.h"

namespace scalestudy::learner {

struct PosteriorSample {
  Vector w;                    // on the unit sphere (psi is invariant to the scale of w)
  double alpha = 1.0;          // in (0, 1]
  double delta = 0.0;          // delta(w) over the trajectory set (single precision, ~1e-7)
  double log_posterior = 0.0;  // log-likelihood of the answers + log prior, up to a constant
  double sigma = 0.0;          // the learned noise level; 0 when sigma is fixed (the model's)
};

// The noise level a sample's likelihood uses: its own when learned, else the model's.
inline double SigmaOf(const PosteriorSample& sample, const FeedbackModel& model) {
  return sample.sigma > 0.0 ? sample.sigma : model.sigma();
}

// How a Posterior's samples were drawn (see PosteriorSampler).
enum class SamplingMethod {
  kPriorDraws,    // no answers: exact draws from the prior
  kChain,         // one Metropolis-Hastings chain, burn-in then thinning
  kResampleMove,  // from the previous posterior: reweighted, resampled and moved
};

// M samples from f(w, alpha | D). Samples are equally weighted.
struct Posterior {
  std::vector<PosteriorSample> samples;
  double acceptance_rate = 1.0;  // of the MH moves (1 for exact prior draws)
  double step_size = 0.05;       // the chain's final, possibly adapted, random-walk step
  SamplingMethod method = SamplingMethod::kPriorDraws;

  Vector MeanW() const;      // E[w | D] (not normalised)
  double MeanAlpha() const;  // E[alpha | D]
  // The sample standard deviations (divisor M - 1; 0 for M < 2) of each w_j and of alpha.
  Vector StdDevW() const;
  double StdDevAlpha() const;
  // Learned sigma: whether the samples carry it, E[sigma | D] and its standard deviation (0 when
  // sigma is fixed).
  bool learns_sigma() const { return !samples.empty() && samples[0].sigma > 0.0; }
  double MeanSigma() const;
  double StdDevSigma() const;
};

// An answer with the feedback model it was given under (a slider with its own epsilon, or soft
// choice): one posterior can hold answers of several kinds, as eq. 19 is a product over the
// answers and each factor uses its own answer's bins. `model` must outlive the sampling.
struct ModelledAnswer {
  Answer answer;
  const FeedbackModel* model = nullptr;
};

struct SamplerOptions {
  int num_samples = 200;    // M, samples kept (reference value)
  int burn_in = 1000;       // MH steps discarded first (reference value)
  int thinning = 50;        // keep one sample every `thinning` steps (reference value)
  double step_size = 0.05;  // initial random-walk step for w and alpha (reference value)
  // Adapt the step during burn-in towards `target_acceptance` (Robbins-Monro on log step).
  // Without it, acceptance collapses to a few percent once the posterior narrows (about 13
  // scale answers at alpha* = 0.25). The kept samples come from a fixed step, so the chain
  // stays a valid MH chain.
  bool adapt_step = true;
  double target_acceptance = 0.3;  // in (0, 1)
  // Probability that a step proposes the antipodal point (-w, alpha) instead of a random-walk
  // move. Answers near 0 leave f symmetric under w -> -w (psi -> -psi); without this move the
  // chain stays in one of the two modes. A deterministic involution, so a valid MH move; it is
  // simply rejected once the answers break the symmetry. In [0, 1).
  double antipodal_probability = 0.1;
  // Updating from a warm start by resample-move (a sequential Monte Carlo step; Chopin 2002):
  // the previous posterior's samples are reweighted by f_new / f_old, resampled, then moved by
  // `move_sweeps` MH sweeps over all of them (each sweep one step per sample, the step adapted
  // between sweeps). 0: always run the chain above. The update falls back to the chain when the
  // reweighted samples' effective size is below `min_effective_fraction` of their number.
  int move_sweeps = 15;
  double min_effective_fraction = 0.1;  // in [0, 1]

  // An error naming the first invalid field, or OK.
  base::Status Validate() const;
};

// What a chain reuses from one SampleInto to the next (the answers in the likelihood's form, the
// chain's vectors). With one per thread, and the Posterior it fills reused too, SampleInto
// allocates nothing once both have grown to the largest call's sizes. Not thread-safe.
class SamplerScratch {
 public:
  SamplerScratch();
  ~SamplerScratch();
  SamplerScratch(SamplerScratch&&) noexcept;
  SamplerScratch& operator=(SamplerScratch&&) noexcept;
  struct Buffers;  // defined where the sampler is

 private:
  friend class PosteriorSampler;
  std::unique_ptr<Buffers> buffers_;
};

// Samples the posterior over (w, alpha) given answers D (eq. 19) with prior w uniform on the
// unit sphere and alpha from `alpha_prior`:
//   f(w, alpha | D) ~ p(w) p(alpha) prod_k P(mu_k | psi(w, alpha; P_k, Q_k)).
// Proposals: w' = normalise(w + step * N(0, I)) (symmetric on the sphere), alpha' = alpha +
// step * U(-1/2, 1/2), rejected outside (0, 1]; and, with antipodal_probability, (-w, alpha).
// With no answers, returns M exact prior draws.
// Answers of several kinds (ModelledAnswer) each use their own model's P(mu | psi).
// When the model learns sigma (FeedbackModel::CreateLearned), the posterior is over (w, alpha,
// sigma), f ~ p(w) p(alpha) p(log sigma) prod_k P(mu_k | psi_k, sigma), with the model's sigma
// prior, and each random-walk step also proposes log sigma' = log sigma + step * N(0, 1)
// (symmetric; the same adapted step). Every answer's model must then learn sigma with the
// same prior (one noise level per user, shared by the feedback kinds).
// Holds references to the set, model and prior: they must outlive the sampler. Thread-safe
// (Sample is const); use one Rng per thread.
class PosteriorSampler {
 public:
  PosteriorSampler(const TrajectorySet& set, const FeedbackModel& model,
                   const AlphaPrior& alpha_prior, SamplerOptions options);

  // `answers` index trajectories of the set and levels of the model's scale; an error names
  // the first out-of-range answer or an invalid option. `warm_start`, when given and not empty,
  // is a posterior of this sampler (or one over a prefix of `answers` with the same priors):
  // with move_sweeps > 0 it is updated by resample-move; otherwise, or when its samples fit
  // the new answers too poorly, the chain starts at its last sample with its tuned step (the
  // paper's reuse of the previous chain).
  base::StatusOr<Posterior> Sample(std::span<const Answer> answers, Rng& rng,
                                   const Posterior* warm_start = nullptr) const;
  // The same for answers of several kinds, each with its own model (the sampler's own model is
  // then unused). With every answer under the sampler's model, the chain is the one above, bit
  // for bit.
  base::StatusOr<Posterior> Sample(std::span<const ModelledAnswer> answers, Rng& rng,
                                   const Posterior* warm_start = nullptr) const;
  // The same chains, written into `out` (its storage reused; `warm_start` may be `out` itself)
  // with `scratch`'s buffers: the server's path, which allocates nothing once warmed up.
  base::Status SampleInto(std::span<const Answer> answers, Rng& rng, const Posterior* warm_start,
                          Posterior& out, SamplerScratch& scratch) const;
  base::Status SampleInto(std::span<const ModelledAnswer> answers, Rng& rng,
                          const Posterior* warm_start, Posterior& out,
                          SamplerScratch& scratch) const;

  // log f(w, alpha [, sigma] | D) up to a constant, with the tabulated likelihood used by the
  // sampler; w need not be normalised; sigma is used only when the model learns it. -infinity
  // outside the prior's support.
  double LogPosterior(std::span<const Answer> answers, const Vector& w, double alpha,
                      double sigma = 0.0) const;
  double LogPosterior(std::span<const ModelledAnswer> answers, const Vector& w, double alpha,
                      double sigma = 0.0) const;

 private:
  base::Status CheckAnswers(std::span<const ModelledAnswer> answers) const;

  const TrajectorySet& set_;
  const FeedbackModel& model_;
  const AlphaPrior& alpha_prior_;
  SamplerOptions options_;
  // The centred features in single precision, column-major, for delta(w) (see ChainState).
  Eigen::MatrixXf centred_features_;
};

}  // namespace scalestudy::learner

#endif  // LEARNER_POSTERIOR_H_
