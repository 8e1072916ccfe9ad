// Learner hot paths at the paper's sizes. Targets (one core of the 2-core CI machine):
//   answer -> updated posterior -> next query, N = 200, d = 10, M = 200, epsilon = 0.1: < 20 ms
//   (issue 30: 3x faster than before resample-move; compare two builds with
//   scripts/bench-learner-side-by-side)
//   the same with sigma learned (log-uniform prior on [0.05, 1]): < 10 ms
//   information gain over all pairs, N = 200, M = 1000: < 50 ms
// Run: build/bench/learner_benchmark --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include <algorithm>

#include "learner/example_set.h"
#include "learner/posterior.h"
#include "learner/query_selection.h"
#include "learner/simulated_user.h"

namespace scalestudy::learner {
namespace {

constexpr int kDimension = 10;

// The machine is a shared VM: report the minimum over repetitions as well as the median.
double Min(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

FeedbackModel Model(double epsilon) {
  return FeedbackModel::Create(SliderScale::Scale(epsilon), 0.1).value();
}

Posterior PriorSamples(const TrajectorySet& set, int m, std::uint64_t seed) {
  Rng rng(seed);
  Posterior posterior;
  for (int i = 0; i < m; ++i) {
    Vector w = rng.UnitVector(set.dimension());
    posterior.samples.push_back({w, 1.0 - rng.Uniform(), set.MaxRewardGap(w), 0.0});
  }
  return posterior;
}

std::vector<Answer> SimulatedAnswers(const TrajectorySet& set, const SliderScale& scale, int k) {
  Rng rng(5);
  const SimulatedUser user(set, rng.UnitVector(set.dimension()), 0.5, 0.1);
  std::vector<Answer> answers;
  for (int i = 0; i < k; ++i) {
    const int p = rng.UniformInt(set.size());
    const int q = (p + 1 + rng.UniformInt(set.size() - 1)) % set.size();
    answers.push_back({p, q, user.AnswerLevel(p, q, scale, rng)});
  }
  return answers;
}

// Args: N, M, levels (21 = epsilon 0.1, 3 = soft choice).
void BM_InformationGainAllPairs(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int m = static_cast<int>(state.range(1));
  const double epsilon = state.range(2) == 21 ? 0.1 : 1.0;
  const TrajectorySet set = MakeExampleTrajectorySet(n, kDimension, 1);
  const FeedbackModel model = Model(epsilon);
  const Posterior posterior = PriorSamples(set, m, 2);
  const auto selector = CreateQuerySelector(QueryStrategy::kInformationGain, set, model);
  Rng rng(1);
  for (auto _ : state) benchmark::DoNotOptimize(selector->Select(posterior, rng));
  state.counters["pairs"] = n * (n - 1) / 2.0;
}
BENCHMARK(BM_InformationGainAllPairs)
    ->ArgsProduct({{120, 200, 500}, {200, 1000}, {21, 3}})
    ->Args({1000, 200, 21})  // large sets (issue 30 item 3)
    ->Args({2000, 200, 21})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ComputeStatistics("min", Min);

// Large sets (issue 30 item 3) where selection runs most: after answers. The posterior over 10
// simulated answers (one chain; the answers' pairs at random). Arg: N; d = 10, M = 200, 21 levels.
void BM_InformationGainAfterTenAnswers(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const TrajectorySet set = MakeExampleTrajectorySet(n, kDimension, 1);
  const FeedbackModel model = Model(0.1);
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, model, prior, SamplerOptions{});
  Rng rng(3);
  const Posterior posterior = sampler.Sample(SimulatedAnswers(set, model.scale(), 10), rng).value();
  const auto selector = CreateQuerySelector(QueryStrategy::kInformationGain, set, model);
  SelectionScratch scratch;
  for (auto _ : state)
    benchmark::DoNotOptimize(selector->SelectWithScratch(posterior, rng, scratch));
  state.counters["pairs"] = n * (n - 1) / 2.0;
}
BENCHMARK(BM_InformationGainAfterTenAnswers)
    ->Arg(200)
    ->Arg(1000)
    ->Arg(2000)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ComputeStatistics("min", Min);

void BM_MaxRegret(benchmark::State& state) {
  const TrajectorySet set = MakeExampleTrajectorySet(200, kDimension, 1);
  const FeedbackModel model = Model(0.1);
  const Posterior posterior = PriorSamples(set, static_cast<int>(state.range(0)), 2);
  const auto selector = CreateQuerySelector(QueryStrategy::kMaxRegret, set, model);
  Rng rng(1);
  for (auto _ : state) benchmark::DoNotOptimize(selector->Select(posterior, rng));
}
BENCHMARK(BM_MaxRegret)
    ->Arg(200)
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ComputeStatistics("min", Min);

// Arg: number of answers K; d = 10, N = 200, M = 200, 11000 MH steps (reference options).
void BM_PosteriorUpdate(benchmark::State& state) {
  const TrajectorySet set = MakeExampleTrajectorySet(200, kDimension, 1);
  const FeedbackModel model = Model(0.1);
  const auto answers = SimulatedAnswers(set, model.scale(), static_cast<int>(state.range(0)));
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, model, prior, SamplerOptions{});
  Rng rng(3);
  Posterior previous = sampler.Sample(answers, rng).value();
  for (auto _ : state) {
    auto next = sampler.Sample(answers, rng, &previous);
    benchmark::DoNotOptimize(next);
  }
}
BENCHMARK(BM_PosteriorUpdate)
    ->Arg(10)
    ->Arg(20)
    ->Arg(40)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ComputeStatistics("min", Min);

// The server's per-answer work at the paper's settings: update the posterior (warm-started)
// after `k` answers, select the next query by information gain; in the buffers of one thread's
// scratch, as the server does.
void AnswerToNextQuery(benchmark::State& state, const FeedbackModel& model, int k) {
  const TrajectorySet set = MakeExampleTrajectorySet(200, kDimension, 1);
  auto answers = SimulatedAnswers(set, model.scale(), k);
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, model, prior, SamplerOptions{});
  const auto selector = CreateQuerySelector(QueryStrategy::kInformationGain, set, model);
  Rng rng(3);
  const Posterior previous = sampler.Sample(answers, rng).value();
  SamplerScratch sampler_scratch;
  SelectionScratch selection_scratch;
  Posterior next;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sampler.SampleInto(answers, rng, &previous, next, sampler_scratch));
    auto query = selector->SelectWithScratch(next, rng, selection_scratch);
    benchmark::DoNotOptimize(query);
  }
}

// The same after a new answer, as the server runs it: the previous posterior is over the first
// k - 1 answers (each posterior from the one before, from the prior), the update adds answer k.
// Arg: k.
void BM_AnswerToNextQueryAfterANewAnswer(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  const TrajectorySet set = MakeExampleTrajectorySet(200, kDimension, 1);
  const FeedbackModel model = Model(0.1);
  const auto answers = SimulatedAnswers(set, model.scale(), k);
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, model, prior, SamplerOptions{});
  const auto selector = CreateQuerySelector(QueryStrategy::kInformationGain, set, model);
  Rng rng(3);
  Posterior previous = sampler.Sample(std::span<const Answer>(), rng).value();
  for (int i = 1; i < k; ++i) {
    previous =
        sampler.Sample(std::span(answers).first(static_cast<size_t>(i)), rng, &previous).value();
  }
  SamplerScratch sampler_scratch;
  SelectionScratch selection_scratch;
  Posterior next;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sampler.SampleInto(answers, rng, &previous, next, sampler_scratch));
    auto query = selector->SelectWithScratch(next, rng, selection_scratch);
    benchmark::DoNotOptimize(query);
  }
}
BENCHMARK(BM_AnswerToNextQueryAfterANewAnswer)
    ->Arg(5)
    ->Arg(10)
    ->Arg(20)
    ->Arg(40)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ComputeStatistics("min", Min);

FeedbackModel LearnedSigmaModel() {
  return FeedbackModel::CreateLearned(SliderScale::Scale(0.1), SigmaPrior{0.05, 1.0}).value();
}

void BM_AnswerToNextQuery(benchmark::State& state) { AnswerToNextQuery(state, Model(0.1), 10); }
BENCHMARK(BM_AnswerToNextQuery)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ComputeStatistics("min", Min);

// Information gain over all pairs with sigma learned, before any answer: the samples' sigmas
// spread over the whole prior, where the pruning bound is weakest. Arg: N.
void BM_InformationGainLearnedSigmaPrior(benchmark::State& state) {
  const TrajectorySet set =
      MakeExampleTrajectorySet(static_cast<int>(state.range(0)), kDimension, 1);
  const FeedbackModel model = LearnedSigmaModel();
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, model, prior, SamplerOptions{});
  Rng rng(3);
  const Posterior posterior = sampler.Sample(std::vector<Answer>{}, rng).value();
  const auto selector = CreateQuerySelector(QueryStrategy::kInformationGain, set, model);
  for (auto _ : state) benchmark::DoNotOptimize(selector->Select(posterior, rng));
}
BENCHMARK(BM_InformationGainLearnedSigmaPrior)
    ->Arg(200)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(3)
    ->ComputeStatistics("min", Min);

// The same with sigma learned: the chain also moves log sigma, the likelihood and information gain
// read each sample's sigma from the (psi, log sigma) tables. Arg: the number of answers.
void BM_AnswerToNextQueryLearnedSigma(benchmark::State& state) {
  AnswerToNextQuery(state, LearnedSigmaModel(), static_cast<int>(state.range(0)));
}
BENCHMARK(BM_AnswerToNextQueryLearnedSigma)
    ->Arg(10)
    ->Arg(40)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ComputeStatistics("min", Min);

}  // namespace
}  // namespace scalestudy::learner
