#include "environments/fetch.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>

#include "learner/rng.h"

namespace scalestudy::environments {
namespace {

constexpr double kPanRadius = 0.12;
constexpr double kPanHeight = 0.12;
constexpr double kHandleRadius = 0.01;
constexpr double kDrinkRadius = 0.03;
constexpr int kPathPoints = 2001;

struct Segment {
  FetchPoint a, b;
};

Segment Handle(int orientation) {
  if (orientation == 0) return {{0.38, 0.0, 0.12}, {0.22, 0.0, 0.20}};
  return {{0.5, 0.12, 0.12}, {0.5, 0.28, 0.20}};
}

double DistanceToSegment(const FetchPoint& p, const Segment& s) {
  const double du = s.b.u - s.a.u, dz = s.b.z - s.a.z, dh = s.b.h - s.a.h;
  const double length2 = du * du + dz * dz + dh * dh;
  double t = ((p.u - s.a.u) * du + (p.z - s.a.z) * dz + (p.h - s.a.h) * dh) / length2;
  t = std::clamp(t, 0.0, 1.0);
  const double eu = p.u - (s.a.u + t * du), ez = p.z - (s.a.z + t * dz),
               eh = p.h - (s.a.h + t * dh);
  return std::sqrt(eu * eu + ez * ez + eh * eh);
}

// Whether a sphere at p of radius r intersects the pan's cylinder.
bool TouchesPanBody(const FetchPoint& p, double r) {
  const double radial = std::hypot(p.u - 0.5, p.z);
  const double outside_radius = std::max(0.0, radial - kPanRadius);
  const double above = std::max(0.0, p.h - kPanHeight);
  return std::hypot(outside_radius, above) < r;
}

}  // namespace

std::string ToString(Drink drink) {
  switch (drink) {
    case Drink::kOrangeJuice:
      return "orange juice";
    case Drink::kWater:
      return "water";
    case Drink::kMilk:
      return "milk";
  }
  return "unknown";
}

FetchPoint FetchPathPoint(const FetchTrajectory& t, double s) {
  const double arc = std::sin(std::numbers::pi * s);
  const bool over = t.route == FetchRoute::kOver;
  const double peak = over ? 0.17 + 0.30 * t.max_height : 0.05 + 0.35 * t.max_height;
  return {s, over ? 0.0 : 0.25 * arc, 0.05 + (peak - 0.05) * arc};
}

std::optional<double> FirstContact(const FetchTrajectory& t) {
  const Segment handle = Handle(t.pan_orientation);
  for (int i = 0; i < kPathPoints; ++i) {
    const double s = static_cast<double>(i) / (kPathPoints - 1);
    const FetchPoint p = FetchPathPoint(t, s);
    if (TouchesPanBody(p, kDrinkRadius) ||
        DistanceToSegment(p, handle) < kDrinkRadius + kHandleRadius) {
      return s;
    }
  }
  return std::nullopt;
}

const std::vector<std::string>& FetchFeatureNames() {
  static const std::vector<std::string> names = {"speed",       "max_height", "drink_orange_juice",
                                                 "drink_water", "drink_milk", "pan_orientation",
                                                 "over_pan",    "hits_pan"};
  return names;
}

std::array<double, 8> FetchFeatures(const FetchTrajectory& t) {
  return {t.speed,
          t.max_height,
          t.drink == Drink::kOrangeJuice ? 1.0 : 0.0,
          t.drink == Drink::kWater ? 1.0 : 0.0,
          t.drink == Drink::kMilk ? 1.0 : 0.0,
          static_cast<double>(t.pan_orientation),
          t.route == FetchRoute::kOver ? 1.0 : 0.0,
          HitsPan(t) ? 1.0 : 0.0};
}

base::StatusOr<FetchSet> GenerateFetchSet(int size, std::uint64_t seed) {
  if (size < 12 || size > 192 || size % 12 != 0) {
    return base::Status::Error("size must be a multiple of 12 in [12, 192], got " +
                               std::to_string(size));
  }
  const int per_cell = size / 12;
  learner::Rng rng(seed);
  std::vector<FetchTrajectory> chosen;
  for (int drink = 0; drink < 3; ++drink) {
    for (int route = 0; route < 2; ++route) {
      for (int orientation = 0; orientation < 2; ++orientation) {
        std::vector<int> combos(16);
        std::iota(combos.begin(), combos.end(), 0);
        for (int i = 15; i > 0; --i) std::swap(combos[i], combos[rng.UniformInt(i + 1)]);
        std::sort(combos.begin(), combos.begin() + per_cell);
        for (int c = 0; c < per_cell; ++c) {
          chosen.push_back({static_cast<Drink>(drink), orientation, static_cast<FetchRoute>(route),
                            (combos[c] / 4) / 3.0, (combos[c] % 4) / 3.0});
        }
      }
    }
  }
  learner::Matrix features(size, 8);
  std::vector<std::string> ids;
  for (int i = 0; i < size; ++i) {
    const auto f = FetchFeatures(chosen[i]);
    for (int j = 0; j < 8; ++j) features(i, j) = f[j];
    char id[16];
    std::snprintf(id, sizeof(id), "f%03d", i);
    ids.push_back(id);
  }
  auto set =
      learner::TrajectorySet::Create(std::move(features), FetchFeatureNames(), std::move(ids));
  if (!set.ok()) return set.status();
  return FetchSet{std::move(set).value(), std::move(chosen)};
}

}  // namespace scalestudy::environments
