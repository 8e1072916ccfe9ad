// P(mu | psi) tabulated for the information-gain kernel: piecewise-linear in psi.
#ifndef LEARNER_PROBABILITY_TABLE_H_
#define LEARNER_PROBABILITY_TABLE_H_

#include <cstddef>
#include <vector>

namespace scalestudy::learner {

class FeedbackModel;

// psi in [-1, 1] is cut into `cells` equal cells of width `spacing`. In cell c (psi from
// psi_c = -1 + c * spacing to psi_c + spacing, t = (psi - psi_c) / spacing in [0, 1]) each
// tabulated quantity is value + t * slope, with values and slopes stored in one block of
// block_size floats per cell (64-byte aligned, a whole number of cache lines):
//   [width values | width slopes | padding]
// Row layout (width a multiple of 4, so that the kernel works in whole SIMD packets):
//  - rows (num_levels + 1 <= kMaxRowWidth): slot j < num_levels is P(mu_j | psi), slot
//    num_levels is the entropy H(P(. | psi)) in bits, so one sum over samples yields both;
//    band_start is 0 for every cell.
//  - bands (finer sliders): slot j is P(mu_{band_start[c] + j} | psi); every level outside the
//    band has P < kBandCutoff at both ends of the cell (treated as 0); the entropy's value and
//    slope follow the slopes.
// Probabilities are floats (the kernel is single precision); values below kBandCutoff are 0,
// which also keeps the float arithmetic free of denormals (each costs ~100 cycles).
struct ProbabilityTable {
  static constexpr double kBandCutoff = 1e-12;
  static constexpr int kMaxRowWidth = 32;

  int num_levels = 0;
  int cells = 0;
  double spacing = 0.0;
  bool rows = true;  // the row layout (else bands)
  int width = 0;
  int block_size = 0;
  std::vector<int> band_start;  // cells

  // The block of cell c: value(c)[j] + t * slope(c)[j].
  const float* value(int c) const { return block_data() + static_cast<size_t>(c) * block_size; }
  const float* slope(int c) const { return value(c) + width; }
  // Interpolated P(mu_level | psi) and entropy (bits) in cell c at fraction t.
  double Probability(int c, double t, int level) const;
  double Entropy(int c, double t) const;

  // Builds the table from the exact model on cells of width min(2e-3, sigma / 50), at the
  // model's sigma or at `sigma` (a learned model's sigma node).
  static ProbabilityTable Build(const FeedbackModel& model);
  static ProbabilityTable Build(const FeedbackModel& model, double sigma);

 private:
  const float* block_data() const;
  std::vector<float> storage_;  // cells x block_size floats, plus alignment slack
};

}  // namespace scalestudy::learner

#endif  // LEARNER_PROBABILITY_TABLE_H_
