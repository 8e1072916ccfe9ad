#include "learner/probability_table.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "learner/feedback_model.h"

namespace learner {

ProbabilityTable ProbabilityTable::Build(const FeedbackModel& model) {
  ProbabilityTable table;
  const int levels = model.num_levels();
  table.num_levels = levels;
  table.cells =
      std::min(40000, static_cast<int>(std::ceil(2.0 / std::min(2e-3, model.sigma() / 50.0))));
  table.spacing = 2.0 / table.cells;

  // Exact probabilities and entropies at the cells + 1 grid points.
  const int points = table.cells + 1;
  std::vector<double> p(static_cast<size_t>(points) * levels);
  std::vector<double> h(points, 0.0);
  for (int g = 0; g < points; ++g) {
    const double psi = g == table.cells ? 1.0 : -1.0 + g * table.spacing;
    for (int k = 0; k < levels; ++k) {
      const double log_p = model.LogProbability(k, psi);
      const double value = std::exp(log_p);
      p[static_cast<size_t>(g) * levels + k] = value;
      if (value > 0.0) h[g] -= value * log_p / std::numbers::ln2;
    }
  }
  auto significant = [&](int g, int k) {
    return p[static_cast<size_t>(g) * levels + k] >= kBandCutoff;
  };

  // Band of each cell: the levels significant at either end.
  std::vector<int> first(table.cells), last(table.cells);
  int widest = 1;
  for (int c = 0; c < table.cells; ++c) {
    int lo = levels, hi = -1;
    for (int k = 0; k < levels; ++k) {
      if (significant(c, k) || significant(c + 1, k)) lo = std::min(lo, k), hi = std::max(hi, k);
    }
    first[c] = lo;
    last[c] = hi;
    widest = std::max(widest, hi - lo + 1);
  }
  const int padded_levels = (levels + 3) / 4 * 4;
  table.width = std::min(padded_levels, (widest + 3) / 4 * 4);
  table.block_size = 2 * table.width + 4;
  table.start.resize(table.cells);
  table.blocks.assign(static_cast<size_t>(table.cells) * table.block_size, 0.0f);
  for (int c = 0; c < table.cells; ++c) {
    const int start = std::clamp(first[c], 0, padded_levels - table.width);
    table.start[c] = start;
    float* value = table.blocks.data() + static_cast<size_t>(c) * table.block_size;
    float* slope = value + table.width;
    for (int j = 0; j < table.width; ++j) {
      const int k = start + j;
      if (k >= levels) break;
      const double left = significant(c, k) ? p[static_cast<size_t>(c) * levels + k] : 0.0;
      const double right = significant(c + 1, k) ? p[static_cast<size_t>(c + 1) * levels + k] : 0.0;
      value[j] = static_cast<float>(left);
      slope[j] = static_cast<float>(right - left);
    }
    float* entropy = value + 2 * table.width;
    entropy[0] = static_cast<float>(h[c]);
    entropy[1] = static_cast<float>(h[c + 1] - h[c]);
  }
  return table;
}

}  // namespace learner
