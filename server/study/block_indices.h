// The indices that locate a question in a participant's study, as distinct types: they are all
// small integers, and a call that swaps two of them (a block's protocol index for its position in
// the participant's order) would still compile and would seed or model the wrong block.
#ifndef SERVER_STUDY_BLOCK_INDICES_H_
#define SERVER_STUDY_BLOCK_INDICES_H_

#include <compare>
#include <cstddef>
#include <cstdint>

namespace scalestudy::study {

// An int that only compares with its own kind. -1 (the default) is "none".
template <typename Tag>
class TypedIndex {
 public:
  constexpr TypedIndex() = default;
  constexpr explicit TypedIndex(int value) : value_(value) {}
  constexpr int value() const { return value_; }
  // For a std::vector's operator[]; the index must not be "none".
  constexpr std::size_t at() const { return static_cast<std::size_t>(value_); }
  constexpr bool has_value() const { return value_ >= 0; }
  friend constexpr auto operator<=>(TypedIndex, TypedIndex) = default;

 private:
  int value_ = -1;
};

// The protocol's index of a block (its "blocks" entry): what its model and selector are.
using BlockIndex = TypedIndex<struct BlockIndexTag>;
// A block's position in the participant's block order (after counterbalancing): what seeds it.
using BlockPosition = TypedIndex<struct BlockPositionTag>;
// A query's index among its block's queries, 0 .. queries - 1 (attention checks not counted).
using QueryIndex = TypedIndex<struct QueryIndexTag>;

// Where the random draws of one participant's block come from: the participant's seed and the
// block's position in their order, the start of every learner::DeriveSeed path of the block (a
// stream, then the draw's count), so that a replay after a restart draws the same numbers.
struct SeedPath {
  std::uint64_t participant_seed = 0;
  BlockPosition position{};
};

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_BLOCK_INDICES_H_
