#include "learner/probability_table.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "learner/feedback_model.h"

namespace scalestudy::learner {
namespace {

constexpr int kAlignFloats = 16;  // 64 bytes

int RoundUp(int x, int multiple) { return (x + multiple - 1) / multiple * multiple; }

}  // namespace

const float* ProbabilityTable::block_data() const {
  const auto address = reinterpret_cast<std::uintptr_t>(storage_.data());
  const auto misalignment = (address / sizeof(float)) % kAlignFloats;
  return storage_.data() + (misalignment == 0 ? 0 : kAlignFloats - misalignment);
}

double ProbabilityTable::Probability(int c, double t, int level) const {
  const int j = level - band_start[c];
  if (j < 0 || j >= width || (rows && j >= num_levels)) return 0.0;
  return value(c)[j] + t * slope(c)[j];
}

double ProbabilityTable::Entropy(int c, double t) const {
  const int j = rows ? num_levels : 2 * width;
  return value(c)[j] + t * value(c)[j + (rows ? width : 1)];
}

ProbabilityTable ProbabilityTable::Build(const FeedbackModel& model) {
  return Build(model, model.sigma());
}

ProbabilityTable ProbabilityTable::Build(const FeedbackModel& model, double sigma) {
  ProbabilityTable table;
  const int levels = model.num_levels();
  table.num_levels = levels;
  table.cells = std::min(40000, static_cast<int>(std::ceil(2.0 / std::min(2e-3, sigma / 50.0))));
  table.spacing = 2.0 / table.cells;

  // Exact probabilities and entropies at the cells + 1 grid points; tiny ones are 0.
  const int points = table.cells + 1;
  std::vector<double> p(static_cast<size_t>(points) * levels);
  std::vector<double> h(points, 0.0);
  for (int g = 0; g < points; ++g) {
    const double psi = g == table.cells ? 1.0 : -1.0 + g * table.spacing;
    for (int k = 0; k < levels; ++k) {
      const double log_p = model.LogProbability(k, psi, sigma);
      const double value = std::exp(log_p);
      p[static_cast<size_t>(g) * levels + k] = value >= kBandCutoff ? value : 0.0;
      if (value > 0.0) h[g] -= value * log_p / std::numbers::ln2;
    }
  }
  auto at = [&](int g, int k) { return p[static_cast<size_t>(g) * levels + k]; };

  table.rows = levels + 1 <= kMaxRowWidth;
  std::vector<int> first(table.cells, 0);
  if (table.rows) {
    table.width = RoundUp(levels + 1, 4);
  } else {
    int widest = 1;
    for (int c = 0; c < table.cells; ++c) {
      int lo = levels, hi = -1;
      for (int k = 0; k < levels; ++k) {
        if (at(c, k) > 0.0 || at(c + 1, k) > 0.0) lo = std::min(lo, k), hi = std::max(hi, k);
      }
      first[c] = lo;
      widest = std::max(widest, hi - lo + 1);
    }
    table.width = std::min(RoundUp(levels, 4), RoundUp(widest, 4));
  }
  table.block_size = RoundUp(2 * table.width + (table.rows ? 0 : 2), kAlignFloats);
  table.band_start.resize(table.cells);
  table.storage_.assign(static_cast<size_t>(table.cells) * table.block_size + kAlignFloats, 0.0f);
  for (int c = 0; c < table.cells; ++c) {
    const int start = std::clamp(first[c], 0, RoundUp(levels, 4) - table.width);
    table.band_start[c] = start;
    float* value = const_cast<float*>(table.value(c));
    float* slope = value + table.width;
    for (int j = 0; j < table.width && start + j < levels; ++j) {
      value[j] = static_cast<float>(at(c, start + j));
      slope[j] = static_cast<float>(at(c + 1, start + j) - at(c, start + j));
    }
    const int entropy_slot = table.rows ? levels : 2 * table.width;
    const int entropy_step = table.rows ? table.width : 1;
    value[entropy_slot] = static_cast<float>(h[c]);
    value[entropy_slot + entropy_step] = static_cast<float>(h[c + 1] - h[c]);
  }
  return table;
}

}  // namespace scalestudy::learner
