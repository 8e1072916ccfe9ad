#include "learner/slider_scale.h"

#include <cmath>
#include <limits>

namespace scalestudy::learner {

base::StatusOr<SliderScale> SliderScale::Create(double epsilon) {
  if (!(epsilon > 0.0 && epsilon <= 2.0)) {
    return base::Status::Error("epsilon must be in (0, 2], got " + std::to_string(epsilon));
  }
  const double intervals = 2.0 / epsilon;
  const double rounded = std::round(intervals);
  if (std::abs(intervals - rounded) > 1e-9 * rounded) {
    return base::Status::Error(
        "epsilon must divide 2 (2 / epsilon an integer, e.g. 0.1, 0.25, 1, 2), got " +
        std::to_string(epsilon));
  }
  if (rounded > 2000) return base::Status::Error("epsilon must be at least 0.001");
  return SliderScale(epsilon, static_cast<int>(rounded) + 1);
}

double SliderScale::Level(int k) const {
  if (k == 0) return -1.0;
  if (k == num_levels_ - 1) return 1.0;
  // Counted from the centre, so that e.g. level 15 of epsilon = 0.1 is exactly 5 * 0.1 = 0.5.
  const int twice_offset = 2 * k - (num_levels_ - 1);
  return twice_offset % 2 == 0 ? (twice_offset / 2) * epsilon_ : twice_offset * epsilon_ / 2.0;
}

int SliderScale::NearestLevel(double x) const {
  if (!(x > -1.0)) return 0;
  if (!(x < 1.0)) return num_levels_ - 1;
  int k = static_cast<int>(std::floor((x + 1.0) / epsilon_ + 0.5));
  if (k >= num_levels_) k = num_levels_ - 1;
  return k;
}

int SliderScale::LevelIndexOf(double value) const {
  if (!std::isfinite(value)) return -1;
  const int k = NearestLevel(value);
  return std::abs(Level(k) - value) <= 1e-6 ? k : -1;
}

double SliderScale::BinLower(int k) const {
  if (k == 0) return -std::numeric_limits<double>::infinity();
  return Level(k) - epsilon_ / 2.0;
}

double SliderScale::BinUpper(int k) const {
  if (k == num_levels_ - 1) return std::numeric_limits<double>::infinity();
  return Level(k) + epsilon_ / 2.0;
}

}  // namespace scalestudy::learner
