// Issue 30 item 2: the learner's answer -> next query path (the posterior updated from a warm
// start, then information gain over all pairs) allocates nothing once its scratch buffers have
// grown. Every heap allocation of this process goes through malloc and its kin (operator new,
// Eigen's aligned allocations), which this executable replaces with counting versions of
// glibc's own (__libc_malloc and the rest); so the count is of allocations, not of reading the
// code. Its own executable, so no other test runs with the replaced malloc, and not built with
// the sanitizers, which replace malloc themselves.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <vector>

#include "learner/example_set.h"
#include "learner/posterior.h"
#include "learner/query_selection.h"
#include "learner/simulated_user.h"

namespace {

std::atomic<bool> counting{false};
std::atomic<long> allocations{0};

void Count() {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* pointer);

void* malloc(std::size_t size) {
  Count();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  Count();
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, std::size_t size) {
  Count();
  return __libc_realloc(pointer, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  Count();
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  Count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  Count();
  void* pointer = __libc_memalign(alignment, size);
  if (pointer == nullptr) return ENOMEM;
  *out = pointer;
  return 0;
}
void free(void* pointer) { __libc_free(pointer); }
}

namespace scalestudy::learner {
namespace {

// Allocations made by `f`.
template <typename F>
long AllocationsOf(F&& f) {
  allocations = 0;
  counting = true;
  f();
  counting = false;
  return allocations.load();
}

TEST(NoAllocationTest, TheCounterSeesOperatorNewAndEigen) {
  EXPECT_EQ(AllocationsOf([] { std::vector<int> v(100); }), 1);
  EXPECT_EQ(AllocationsOf([] {
              Vector v = Vector::Ones(64);
              (void)v;
            }),
            1);
  EXPECT_EQ(AllocationsOf([] {}), 0);
}

// The paper's settings: N = 200, d = 10, M = 200, epsilon = 0.1, 11000 MH steps per answer.
TEST(NoAllocationTest, TwentyAnswersToNextQueriesAllocateNothingAfterWarmUp) {
  const TrajectorySet set = MakeExampleTrajectorySet(200, 10, 1);
  const FeedbackModel model = FeedbackModel::Create(SliderScale::Scale(0.1), 0.1).value();
  const UniformAlphaPrior prior;
  const PosteriorSampler sampler(set, model, prior, SamplerOptions{});
  const auto selector = CreateQuerySelector(QueryStrategy::kInformationGain, set, model);
  Rng user_rng(11), rng(3), same_rng(3);
  const SimulatedUser user(set, user_rng.UnitVector(set.dimension()), 0.5, 0.1);
  SamplerScratch sampler_scratch;
  SelectionScratch selection_scratch;
  constexpr int kWarmUp = 3, kCounted = 20;
  std::vector<Answer> answers;
  answers.reserve(kWarmUp + kCounted);
  Posterior current = sampler.Sample(answers, rng).value(), next = current;
  // The allocating calls beside, from the same seeds: the scratch changes nothing in the result.
  Posterior same = sampler.Sample(answers, same_rng).value();
  long counted = 0;
  for (int a = 0; a < kWarmUp + kCounted; ++a) {
    base::StatusOr<Query> query = Query{};
    base::Status sampled;
    const long made = AllocationsOf([&] {
      query = selector->SelectWithScratch(current, rng, selection_scratch);
      if (!query.ok()) return;
      answers.push_back(
          {query->p, query->q, user.AnswerLevel(query->p, query->q, model.scale(), user_rng)});
      sampled = sampler.SampleInto(answers, rng, &current, next, sampler_scratch);
      std::swap(current, next);
    });
    ASSERT_TRUE(query.ok() && sampled.ok()) << a;
    if (a >= kWarmUp) counted += made;
    const Query expected = selector->Select(same, same_rng).value();
    ASSERT_EQ(std::pair(query->p, query->q), std::pair(expected.p, expected.q)) << a;
    same = sampler.Sample(answers, same_rng, &same).value();
    ASSERT_EQ(current.samples.back().w, same.samples.back().w) << a;
    ASSERT_EQ(current.step_size, same.step_size) << a;
  }
  EXPECT_EQ(counted, 0) << "allocations over " << kCounted << " answers after warm-up";
}

}  // namespace
}  // namespace scalestudy::learner
