#include "learner/learning_run.h"

#include "learner/metrics.h"

namespace scalestudy::learner {

base::StatusOr<std::vector<IterationMetrics>> RunLearning(
    const TrajectorySet& set, const FeedbackModel& model, const QuerySelector& selector,
    const SimulatedUser& user, const FeedbackModel& validation_model,
    std::span<const Answer> validation, const LearningRunConfig& config, Rng& rng) {
  const UniformAlphaPrior alpha_prior;
  const PosteriorSampler sampler(set, model, alpha_prior, config.sampler);
  std::vector<Answer> answers;
  std::vector<IterationMetrics> history;

  SamplerScratch sampler_scratch;
  SelectionScratch selection_scratch;
  auto posterior = sampler.Sample(answers, rng);
  if (!posterior.ok()) return posterior.status();
  Posterior next;
  auto record = [&](int k, const Posterior& p, double score) {
    const Vector mean_w = p.MeanW();
    history.push_back({k, Alignment(mean_w, user.w_true()),
                       RelativeReward(set, mean_w, user.w_true()),
                       ValidationLogLikelihood(set, validation_model, p, validation),
                       p.acceptance_rate, score, p.learns_sigma() ? p.MeanSigma() : model.sigma()});
  };
  record(0, *posterior, 0.0);
  for (int k = 1; k <= config.iterations; ++k) {
    auto query = selector.SelectWithScratch(*posterior, rng, selection_scratch);
    if (!query.ok()) return query.status();
    answers.push_back(
        {query->p, query->q, user.AnswerLevel(query->p, query->q, model.scale(), rng)});
    if (base::Status s = sampler.SampleInto(answers, rng, &*posterior, next, sampler_scratch);
        !s.ok())
      return s;
    std::swap(*posterior, next);
    record(k, *posterior, query->score);
  }
  return history;
}

}  // namespace scalestudy::learner
