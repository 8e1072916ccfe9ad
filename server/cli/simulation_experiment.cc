#include "cli/simulation_experiment.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "learner/feedback_model.h"
#include "learner/simulated_user.h"
#include "learner/slider_scale.h"

namespace scalestudy {
namespace {

using learner::Answer;
using learner::IterationMetrics;
using learner::Rng;

Summary Summarise(const std::vector<double>& values) {
  Summary s;
  if (values.empty()) return s;
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / values.size();
  if (values.size() > 1) {
    double squares = 0.0;
    for (double v : values) squares += (v - s.mean) * (v - s.mean);
    s.std = std::sqrt(squares / (values.size() - 1));
  }
  return s;
}

// One learning run: a hidden user at one alpha*, under one feedback type and one algorithm.
struct Task {
  int user;
  int alpha;
  int feedback;
  int algorithm;
};

// The learner's side of the simulation: a model per feedback type (fixed at the learner's sigma,
// or learning it), a selector per (feedback, algorithm), and the model the validation answers
// are scored under (a learned sigma: each sample's own).
struct SimulationLearners {
  std::vector<learner::FeedbackModel> models;  // per feedback type
  std::vector<std::vector<std::unique_ptr<learner::QuerySelector>>> selectors;
  learner::SliderScale validation_scale;
  learner::FeedbackModel validation_model;
};

base::StatusOr<SimulationLearners> MakeLearners(const learner::TrajectorySet& set,
                                                const SimulationSpec& spec) {
  auto model_of = [&](const learner::SliderScale& scale) {
    return spec.learned_sigma
               ? learner::FeedbackModel::CreateLearned(scale, *spec.learned_sigma)
               : learner::FeedbackModel::Create(scale, spec.learner_sigma.value_or(spec.sigma));
  };
  std::vector<learner::FeedbackModel> models;
  for (const auto& f : spec.feedback) {
    auto scale = learner::SliderScale::Create(f.epsilon);
    if (!scale.ok())
      return base::Status::Error("feedback " + f.name + ": " + scale.status().message());
    auto model = model_of(*scale);
    if (!model.ok()) return model.status();
    models.push_back(*model);
  }
  auto validation_scale = learner::SliderScale::Create(spec.validation_epsilon);
  if (!validation_scale.ok()) return validation_scale.status();
  auto validation_model = model_of(*validation_scale);
  if (!validation_model.ok()) return validation_model.status();
  SimulationLearners out{std::move(models), {}, *validation_scale, *validation_model};
  out.selectors.resize(out.models.size());
  for (size_t f = 0; f < out.models.size(); ++f)
    for (auto algorithm : spec.algorithms)
      out.selectors[f].push_back(learner::CreateQuerySelector(algorithm, set, out.models[f]));
  return out;
}

// The hidden users w* and their validation pairs, fixed by the seed alone.
struct HiddenUsers {
  std::vector<learner::Vector> w_true;
  std::vector<std::vector<std::pair<int, int>>> validation_pairs;
};

HiddenUsers DrawHiddenUsers(const learner::TrajectorySet& set, const SimulationSpec& spec) {
  HiddenUsers out;
  for (int u = 0; u < spec.users; ++u) {
    Rng rng(learner::DeriveSeed(spec.seed, {0, static_cast<std::uint64_t>(u)}));
    out.w_true.push_back(rng.UnitVector(set.dimension()));
    std::vector<std::pair<int, int>> pairs;
    for (int v = 0; v < spec.validation_queries; ++v) {
      const int p = rng.UniformInt(set.size());
      int q = rng.UniformInt(set.size() - 1);
      if (q >= p) ++q;
      pairs.emplace_back(p, q);
    }
    out.validation_pairs.push_back(std::move(pairs));
  }
  return out;
}

std::vector<Task> TasksOf(const SimulationSpec& spec) {
  std::vector<Task> tasks;
  for (int u = 0; u < spec.users; ++u)
    for (int a = 0; a < static_cast<int>(spec.alphas.size()); ++a)
      for (int f = 0; f < static_cast<int>(spec.feedback.size()); ++f)
        for (int g = 0; g < static_cast<int>(spec.algorithms.size()); ++g)
          tasks.push_back({u, a, f, g});
  return tasks;
}

// One task's metrics per iteration. Seeded from (seed, user, alpha) only: the conditions are
// paired.
base::StatusOr<std::vector<IterationMetrics>> RunTask(const learner::TrajectorySet& set,
                                                      const SimulationSpec& spec,
                                                      const SimulationLearners& learners,
                                                      const HiddenUsers& users, const Task& task) {
  const learner::SimulatedUser user(set, users.w_true[task.user], spec.alphas[task.alpha],
                                    spec.sigma);
  const auto u = static_cast<std::uint64_t>(task.user);
  const auto a = static_cast<std::uint64_t>(task.alpha);
  Rng validation_rng(learner::DeriveSeed(spec.seed, {1, u, a}));
  std::vector<Answer> validation;
  for (const auto& [p, q] : users.validation_pairs[task.user])
    validation.push_back({p, q, user.AnswerLevel(p, q, learners.validation_scale, validation_rng)});
  learner::LearningRunConfig config;
  config.iterations = spec.iterations;
  config.sampler = spec.sampler;
  Rng rng(learner::DeriveSeed(spec.seed, {2, u, a}));
  return learner::RunLearning(set, learners.models[task.feedback],
                              *learners.selectors[task.feedback][task.algorithm], user,
                              learners.validation_model, validation, config, rng);
}

// Every task on `threads` threads; the histories in task order, or the first error.
base::StatusOr<std::vector<std::vector<IterationMetrics>>> RunTasks(
    const std::vector<Task>& tasks, int threads,
    const std::function<base::StatusOr<std::vector<IterationMetrics>>(const Task&)>& run,
    const std::function<void(int, int)>& progress) {
  std::vector<std::vector<IterationMetrics>> histories(tasks.size());
  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::mutex error_mutex;
  base::Status first_error;
  auto worker = [&] {
    for (size_t t = next++; t < tasks.size(); t = next++) {
      auto history = run(tasks[t]);
      if (!history.ok()) {
        std::lock_guard lock(error_mutex);
        if (first_error.ok()) first_error = history.status();
        continue;
      }
      histories[t] = std::move(history).value();
      const int finished = ++done;
      if (progress) progress(finished, static_cast<int>(tasks.size()));
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  if (!first_error.ok()) return first_error;
  return histories;
}

// The runs of feedback `f` with algorithm `g`, summarised per iteration k = 0 .. K.
ConditionResult SummariseCondition(const SimulationSpec& spec, const std::vector<Task>& tasks,
                                   const std::vector<std::vector<IterationMetrics>>& histories,
                                   int f, int g) {
  ConditionResult condition{spec.feedback[f], spec.algorithms[g], 0, {}};
  std::vector<const std::vector<IterationMetrics>*> runs;
  for (size_t t = 0; t < tasks.size(); ++t)
    if (tasks[t].feedback == f && tasks[t].algorithm == g) runs.push_back(&histories[t]);
  condition.runs = static_cast<int>(runs.size());
  for (int k = 0; k <= spec.iterations; ++k) {
    std::vector<double> alignment, reward, log_likelihood, acceptance, sigma;
    for (const auto* run : runs) {
      alignment.push_back((*run)[k].alignment);
      reward.push_back((*run)[k].relative_reward);
      log_likelihood.push_back((*run)[k].log_likelihood);
      acceptance.push_back((*run)[k].acceptance_rate);
      sigma.push_back((*run)[k].sigma);
    }
    condition.iterations.push_back({k, Summarise(alignment), Summarise(reward),
                                    Summarise(log_likelihood), Summarise(acceptance),
                                    Summarise(sigma)});
  }
  return condition;
}

}  // namespace

base::Status SimulationSpec::Validate() const {
  auto invalid = [](const char* field, const std::string& what) {
    return base::Status::InvalidArgument(field, std::string(field) + ": " + what);
  };
  if (feedback.empty()) return invalid("feedback", "no feedback type given");
  if (algorithms.empty()) return invalid("algorithm", "no algorithm given");
  if (users < 1) return invalid("users", "must be at least 1");
  if (alphas.empty()) return invalid("alphas", "no alpha given");
  for (double a : alphas)
    if (!(a > 0.0 && a <= 1.0)) return invalid("alphas", "must be in (0, 1]");
  if (!(sigma > 0.0)) return invalid("sigma", "must be positive");
  if (learner_sigma && !(*learner_sigma >= 1e-3 && *learner_sigma <= 100.0))
    return invalid("learner-sigma", "must be in [0.001, 100]");
  if (learned_sigma) {
    if (learner_sigma) return invalid("learn-sigma", "cannot be given with --learner-sigma");
    if (auto s = learned_sigma->Validate(); !s.ok()) return invalid("learn-sigma", s.message());
  }
  if (iterations < 0) return invalid("iterations", "must be non-negative");
  if (validation_queries < 0) return invalid("validation", "must be >= 0");
  if (threads < 1) return invalid("threads", "must be at least 1");
  if (auto s = sampler.Validate(); !s.ok()) return invalid("sampler", s.message());
  return base::Status::Ok();
}

base::StatusOr<SimulationResult> RunSimulation(const learner::TrajectorySet& set,
                                               const SimulationSpec& spec,
                                               const std::function<void(int, int)>& progress) {
  if (base::Status s = spec.Validate(); !s.ok()) return s;
  auto learners = MakeLearners(set, spec);
  if (!learners.ok()) return learners.status();
  const HiddenUsers users = DrawHiddenUsers(set, spec);
  const std::vector<Task> tasks = TasksOf(spec);
  const auto start = std::chrono::steady_clock::now();
  auto histories = RunTasks(
      tasks, spec.threads,
      [&](const Task& task) { return RunTask(set, spec, *learners, users, task); }, progress);
  if (!histories.ok()) return histories.status();
  SimulationResult result;
  result.wall_time_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (int f = 0; f < static_cast<int>(spec.feedback.size()); ++f)
    for (int g = 0; g < static_cast<int>(spec.algorithms.size()); ++g)
      result.conditions.push_back(SummariseCondition(spec, tasks, *histories, f, g));
  return result;
}

}  // namespace scalestudy
