// P(mu | psi) tabulated for the information-gain kernel: piecewise-linear in psi, banded.
#ifndef LEARNER_PROBABILITY_TABLE_H_
#define LEARNER_PROBABILITY_TABLE_H_

#include <cstddef>
#include <vector>

namespace learner {

class FeedbackModel;

// psi in [-1, 1] is cut into `cells` equal cells of width `spacing`. In cell c (psi from
// psi_c = -1 + c * spacing to psi_c + spacing, t = (psi - psi_c) / spacing in [0, 1]):
//   P(mu_{start[c] + j} | psi) ~= value(c)[j] + t * slope(c)[j],  j < width,
//   H(P(. | psi)) in bits     ~= entropy(c)[0] + t * entropy(c)[1],
// and every level outside the band has P < kBandCutoff at both ends of the cell (treated as 0).
// width is a multiple of 4, and start[c] + width <= num_levels rounded up to a multiple of 4.
// A cell's values, slopes and entropy are contiguous (one block of block_size floats), so the
// kernel reads one small block per sample. Probabilities are floats (the kernel is single
// precision); values below kBandCutoff are 0, which also keeps the float arithmetic free of
// denormals (each costs ~100 cycles).
struct ProbabilityTable {
  static constexpr double kBandCutoff = 1e-12;

  int num_levels = 0;
  int cells = 0;
  double spacing = 0.0;
  int width = 0;
  int block_size = 0;         // 2 * width + 4
  std::vector<int> start;     // cells
  std::vector<float> blocks;  // cells x block_size: width values, width slopes, entropy, slope

  const float* value(int c) const { return blocks.data() + static_cast<size_t>(c) * block_size; }
  const float* slope(int c) const { return value(c) + width; }
  const float* entropy(int c) const { return value(c) + 2 * width; }

  // Builds the table from the exact model on cells of width min(2e-3, sigma / 50).
  static ProbabilityTable Build(const FeedbackModel& model);
};

}  // namespace learner

#endif  // LEARNER_PROBABILITY_TABLE_H_
