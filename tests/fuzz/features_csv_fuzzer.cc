// libFuzzer target: the features CSV loader on arbitrary text: a trajectory set or an error naming
// line and column, never a crash.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "learner/trajectory_set.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto set = scalestudy::learner::ParseTrajectorySetCsv(text, "fuzz.csv");
  if (set.ok() && (set->size() < 2 || set->dimension() < 1)) __builtin_trap();  // the contract
  if (!set.ok() && set.status().message().empty()) __builtin_trap();
  return 0;
}
