#include "analysis/mixed_validation.h"

#include <algorithm>
#include <charconv>
#include <map>

#include "learner/metrics.h"

namespace scalestudy::analysis {
namespace {

using base::Status;

int BlockIndexOf(const study::Protocol& protocol, const std::string& id) {
  for (size_t i = 0; i < protocol.blocks.size(); ++i)
    if (protocol.blocks[i].id == id) return static_cast<int>(i);
  return -1;
}

bool ParseInt(std::string_view text, int& out) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), out);
  return error == std::errc() && end == text.data() + text.size();
}

}  // namespace

base::StatusOr<MixedValidationSpec> ParseMixedValidation(const study::Protocol& protocol,
                                                         std::string_view text, int learn_from) {
  MixedValidationSpec spec;
  spec.learn_from = learn_from;
  for (size_t at = 0; at <= text.size();) {
    const size_t comma = std::min(text.find(',', at), text.size());
    const std::string part(text.substr(at, comma - at));
    at = comma + 1;
    const size_t colon = part.find(':'),
                 dash = part.find('-', colon == std::string::npos ? 0 : colon);
    ValidationPart p;
    if (colon == std::string::npos || dash == std::string::npos ||
        !ParseInt(std::string_view(part).substr(colon + 1, dash - colon - 1), p.first) ||
        !ParseInt(std::string_view(part).substr(dash + 1), p.last))
      return Status::InvalidArgument(
          "mixed-validation", "'" + part + "': expected BLOCK:FIRST-LAST, e.g. validation:1-3");
    p.block_id = part.substr(0, colon);
    const int index = BlockIndexOf(protocol, p.block_id);
    if (index < 0)
      return Status::InvalidArgument("mixed-validation",
                                     "'" + part + "': no block '" + p.block_id + "'");
    const int queries = protocol.blocks[static_cast<size_t>(index)].queries;
    if (p.first < 1 || p.last < p.first || p.last > queries)
      return Status::InvalidArgument(
          "mixed-validation",
          "'" + part + "': the range must be in [1, " + std::to_string(queries) + "]");
    spec.parts.push_back(p);
  }
  int learning = 0;
  for (const study::Block& block : protocol.blocks) {
    if (block.role != study::BlockRole::kLearning) continue;
    ++learning;
    if (learn_from < 1 || learn_from > block.queries)
      return Status::InvalidArgument(
          "first-answers",
          "k must be in [1, " + std::to_string(block.queries) + "] (block '" + block.id + "')");
    for (const ValidationPart& p : spec.parts) {
      if (p.block_id == block.id && p.first <= learn_from)
        return Status::InvalidArgument(
            "mixed-validation", "block '" + block.id + "': answers " + std::to_string(p.first) +
                                    ".. are validated on and among its first " +
                                    std::to_string(learn_from) + " learned from; lower k");
    }
  }
  if (learning == 0)
    return Status::InvalidArgument("first-answers", "the protocol has no learning block");
  return spec;
}

base::StatusOr<std::vector<ParticipantMeasures>> MeasureOnMixedValidation(
    const study::Protocol& protocol, const study::StudyLearner& learner,
    const std::vector<store::ParticipantResults>& participants, const MixedValidationSpec& spec) {
  const learner::TrajectorySet& set = learner.set();
  std::vector<ParticipantMeasures> out;
  for (const store::ParticipantResults& participant : participants) {
    // The answers of each block index, in the order answered, and the block's position.
    std::map<int, std::vector<learner::Answer>> answers;
    std::map<int, int> position_of;
    std::vector<std::vector<learner::Answer>> by_position(participant.block_order.size());
    auto listed = LearnerAnswers(protocol, participant, set);
    if (!listed.ok()) return listed.status();
    for (const LearnerAnswer& a : *listed) {
      answers[a.block_index].push_back(a.answer);
      position_of[a.block_index] = a.block_position;
      by_position[static_cast<size_t>(a.block_position)].push_back(a.answer);
    }
    std::vector<learner::ValidationAnswers> validation;
    bool complete = true;
    for (const ValidationPart& part : spec.parts) {
      const int index = BlockIndexOf(protocol, part.block_id);
      const auto& list = answers[index];
      if (static_cast<int>(list.size()) < part.last) {
        complete = false;
        break;
      }
      validation.push_back({&learner.model(study::BlockIndex(index)),
                            std::span<const learner::Answer>(list).subspan(
                                static_cast<size_t>(part.first - 1),
                                static_cast<size_t>(part.last - part.first + 1))});
    }
    if (!complete) continue;
    ParticipantMeasures measures;
    measures.participant_id = participant.id;
    measures.label = participant.label;
    measures.status = std::string(study::ToString(participant.status));
    measures.protocol_version = participant.protocol_version;
    for (size_t index = 0; index < protocol.blocks.size(); ++index) {
      if (protocol.blocks[index].role != study::BlockRole::kLearning) continue;
      const auto& list = answers[static_cast<int>(index)];
      if (static_cast<int>(list.size()) < spec.learn_from) continue;
      // A block with a prior starts from that block's final posterior (all its answers).
      const study::SeedPath path{participant.seed,
                                 study::BlockPosition(position_of[static_cast<int>(index)])};
      auto start = learner.StartOf(participant.block_order, path, by_position);
      if (!start.ok()) return start.status();
      auto posterior = learner.Replay(
          study::BlockIndex(static_cast<int>(index)), path,
          std::span<const learner::Answer>(list).first(static_cast<size_t>(spec.learn_from)),
          *start);
      if (!posterior.ok()) return posterior.status();
      measures.validation_log_likelihood[static_cast<int>(index)] =
          learner::ValidationLogLikelihood(set, *posterior, validation);
    }
    out.push_back(std::move(measures));
  }
  return out;
}

}  // namespace scalestudy::analysis
