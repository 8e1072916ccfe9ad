#include "analysis/sigma_fit.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>

#include "analysis/bar_chart_svg.h"
#include "analysis/study_measures.h"
#include "learner/alpha_prior.h"
#include "learner/feedback_model.h"
#include "learner/metrics.h"
#include "learner/rng.h"
#include "learner/slider_scale.h"

namespace scalestudy::analysis {
namespace {

using base::Status;

base::StatusOr<double> ParseNumber(std::string_view text, const std::string& what) {
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
    return Status::InvalidArgument("fit-sigma", what + " '" + std::string(text) +
                                                    "' is not a number (expected FROM:TO:STEP, "
                                                    "e.g. 0.05:1.00:0.05)");
  return value;
}

// A participant's answers as the learner takes them, under the candidate sigma's models.
struct ParticipantAnswers {
  std::vector<learner::ModelledAnswer> learning;
  std::map<const learner::FeedbackModel*, std::vector<learner::Answer>> validation;
};

}  // namespace

base::StatusOr<std::vector<double>> ParseSigmaGrid(std::string_view text) {
  std::vector<std::string_view> parts;
  for (size_t at = 0;;) {
    const size_t colon = text.find(':', at);
    parts.push_back(text.substr(at, colon == std::string_view::npos ? colon : colon - at));
    if (colon == std::string_view::npos) break;
    at = colon + 1;
  }
  if (parts.size() != 3)
    return Status::InvalidArgument(
        "fit-sigma",
        "expected FROM:TO:STEP (e.g. 0.05:1.00:0.05), got '" + std::string(text) + "'");
  auto from = ParseNumber(parts[0], "FROM"), to = ParseNumber(parts[1], "TO"),
       step = ParseNumber(parts[2], "STEP");
  for (const auto* v : {&from, &to, &step})
    if (!v->ok()) return v->status();
  if (!(*step > 0)) return Status::InvalidArgument("fit-sigma", "STEP must be positive");
  if (*from < 0.001 || *to > 100 || *from > *to)
    return Status::InvalidArgument("fit-sigma",
                                   "need 0.001 <= FROM <= TO <= 100 (the learner's sigma range)");
  const double count = std::floor((*to - *from) / *step + 1e-3) + 1;
  if (count > 1000) return Status::InvalidArgument("fit-sigma", "at most 1000 values of sigma");
  std::vector<double> grid;
  for (int i = 0; i < static_cast<int>(count); ++i) grid.push_back(*from + i * *step);
  return grid;
}

base::StatusOr<SigmaFit> FitSigma(const study::Protocol& protocol,
                                  const learner::TrajectorySet& set,
                                  const std::vector<store::ParticipantResults>& participants,
                                  const std::vector<double>& sigmas,
                                  const learner::SamplerOptions& sampler_options) {
  if (sigmas.empty()) return Status::InvalidArgument("fit-sigma", "no value of sigma to try");
  const learner::UniformAlphaPrior alpha_prior;
  SigmaFit fit;
  for (size_t candidate = 0; candidate < sigmas.size(); ++candidate) {
    const double sigma = sigmas[candidate];
    // One model per block at this sigma (each block keeps its own epsilon).
    std::vector<learner::FeedbackModel> models;
    for (const study::Block& block : protocol.blocks) {
      auto model = learner::FeedbackModel::Create(
          learner::SliderScale::Scale(block.feedback.epsilon), sigma);
      if (!model.ok()) return model.status();
      models.push_back(std::move(model).value());
    }
    double total = 0.0;
    int counted = 0;
    for (const store::ParticipantResults& p : participants) {
      auto listed = LearnerAnswers(protocol, p, set);
      if (!listed.ok()) return listed.status();
      ParticipantAnswers answers;
      for (const LearnerAnswer& a : *listed) {
        const learner::FeedbackModel* model = &models[static_cast<size_t>(a.block_index)];
        if (a.role == study::BlockRole::kLearning)
          answers.learning.push_back({a.answer, model});
        else
          answers.validation[model].push_back(a.answer);
      }
      if (answers.learning.empty() || answers.validation.empty()) continue;
      // The sampler's own model is unused: every answer carries its block's.
      const learner::PosteriorSampler sampler(set, models.front(), alpha_prior, sampler_options);
      learner::Rng rng(p.seed ^ (0x9E3779B97F4A7C15ULL * (candidate + 1)));
      auto posterior = sampler.Sample(answers.learning, rng);
      if (!posterior.ok()) return posterior.status();
      std::vector<learner::ValidationAnswers> validation;
      for (const auto& [model, list] : answers.validation) validation.push_back({model, list});
      total += learner::ValidationLogLikelihood(set, *posterior, validation);
      ++counted;
    }
    if (counted == 0)
      return Status::InvalidArgument(
          "fit-sigma", "no participant has both learning and validation answers to fit sigma on");
    fit.participants = counted;
    fit.curve.push_back({sigma, total});
  }
  fit.best_sigma = fit.curve.front().sigma;
  double best = fit.curve.front().log_likelihood;
  for (const SigmaFitPoint& point : fit.curve) {
    if (point.log_likelihood > best) {
      best = point.log_likelihood;
      fit.best_sigma = point.sigma;
    }
  }
  return fit;
}

std::string SigmaFitSvg(const SigmaFit& fit) {
  BarChart chart;
  chart.title =
      "Validation log-likelihood by sigma (" + std::to_string(fit.participants) + " participants)";
  chart.value_label = "sum of log P(D_val | D)";
  for (const SigmaFitPoint& point : fit.curve) {
    char label[32];
    std::snprintf(label, sizeof(label), point.sigma == fit.best_sigma ? "%.3g *" : "%.3g",
                  point.sigma);
    chart.bars.push_back({label, point.log_likelihood, 0.0, 0});
  }
  return BarChartSvg(chart);
}

}  // namespace scalestudy::analysis
