#include "vocabulary/step_kind.h"

namespace scalestudy::study {
namespace {

bool IsPlainWord(std::string_view word) {
  if (word.empty() || word.front() < 'a' || word.front() > 'z') return false;
  for (char c : word)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

}  // namespace

std::string_view ToString(const StepKind& kind) { return kind.word(); }

base::StatusOr<StepKind> ParseStepKind(std::string_view word) {
  if (!IsPlainWord(word))
    return base::Status::InvalidArgument(
        "", "step kind '" + std::string(word) +
                "' is not a plain word (a lowercase letter, then lowercase letters, digits, '_')");
  return StepKind(std::string(word));
}

}  // namespace scalestudy::study
