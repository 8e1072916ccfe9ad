// The kind of a step a participant is shown (steps.kind, a step's "kind" on the wire): unlike
// the closed enums of vocabulary.h, an open word. Each step type declares its own
// (server/study/steps/, registered in steps/step_types.cc), so a new kind adds no word here and
// no SQL lists the kinds. The store keeps any plain word it reads; the study refuses a stored
// kind it has no step type for (study/session.cc).
#ifndef SERVER_VOCABULARY_STEP_KIND_H_
#define SERVER_VOCABULARY_STEP_KIND_H_

#include <compare>
#include <string>
#include <string_view>
#include <utility>

#include "base/status.h"

namespace scalestudy::study {

class StepKind {
 public:
  StepKind() = default;  // no kind yet: an empty word
  explicit StepKind(std::string word) : word_(std::move(word)) {}

  const std::string& word() const { return word_; }
  friend auto operator<=>(const StepKind&, const StepKind&) = default;

 private:
  std::string word_;
};

std::string_view ToString(const StepKind& kind);
// `word` as a kind when it is a plain word (a lowercase letter, then lowercase letters, digits
// and '_'); else kInvalidArgument (no field: the caller knows which field it read).
base::StatusOr<StepKind> ParseStepKind(std::string_view word);

}  // namespace scalestudy::study

#endif  // SERVER_VOCABULARY_STEP_KIND_H_
