#include "analysis/study_measures.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "learner/metrics.h"
#include "store/step_table.h"
#include "study/steps/step_type.h"

namespace scalestudy::analysis {
namespace {

using base::Status;
using nlohmann::json;
using study::Block;

std::string AlgorithmLabel(study::Algorithm algorithm) {
  switch (algorithm) {
    case study::Algorithm::kInformationGain:
      return "Information Gain";
    case study::Algorithm::kMaxRegret:
      return "Max Regret";
    case study::Algorithm::kRandom:
      return "Random";
  }
  return "";
}

// The median of the answered queries' response times (the mean of the middle two for an even
// count); none when no answer has one.
std::optional<double> MedianResponseMs(const store::ParticipantResults& participant) {
  std::vector<double> times;
  for (const auto& a : participant.answers)
    if (a.rt_ms) times.push_back(static_cast<double>(*a.rt_ms));
  if (times.empty()) return std::nullopt;
  std::sort(times.begin(), times.end());
  const size_t n = times.size();
  return n % 2 ? times[n / 2] : (times[n / 2 - 1] + times[n / 2]) / 2.0;
}

}  // namespace

std::vector<Condition> LearningConditions(const study::Protocol& protocol) {
  std::vector<Condition> conditions;
  for (int i = 0; i < static_cast<int>(protocol.blocks.size()); ++i) {
    const Block& block = protocol.blocks[i];
    if (block.role != study::BlockRole::kLearning) continue;
    const bool scale = block.feedback.kind == study::FeedbackKind::kScale;
    conditions.push_back(
        {i, block.id, std::string(study::ToString(block.feedback.kind)),
         std::string(study::ToString(block.algorithm)),
         std::string(scale ? "Scale" : "Soft Choice") + " - " + AlgorithmLabel(block.algorithm)});
  }
  return conditions;
}

std::vector<std::string> SurveyLikertFields(const study::Protocol& protocol) {
  std::vector<std::string> fields;
  for (const auto& field : protocol.post_survey)
    if (field.type == study::FormFieldType::kLikert) fields.push_back(field.id);
  return fields;
}

base::StatusOr<std::vector<LearnerAnswer>> LearnerAnswers(
    const study::Protocol& protocol, const store::ParticipantResults& participant,
    const learner::TrajectorySet& set) {
  std::vector<LearnerAnswer> out;
  out.reserve(participant.answers.size());
  for (const store::AnsweredQueryResult& a : participant.answers) {
    const bool known_position = a.block_position >= 0 &&
                                a.block_position < static_cast<int>(participant.block_order.size());
    const int index =
        known_position ? participant.block_order[static_cast<size_t>(a.block_position)] : -1;
    if (index < 0 || index >= static_cast<int>(protocol.blocks.size()))
      return Status::Error("participant " + std::to_string(participant.id) +
                           ": an answer of unknown block position " +
                           std::to_string(a.block_position));
    const int p = set.IndexOf(a.trajectory_a), q = set.IndexOf(a.trajectory_b);
    if (p < 0 || q < 0)
      return Status::Error("participant " + std::to_string(participant.id) + ": trajectory '" +
                           (p < 0 ? a.trajectory_a : a.trajectory_b) +
                           "' is not in the trajectory set (is it the study's features file?)");
    out.push_back({index, a.block_position, a.role, {p, q, a.level}});
  }
  return out;
}

base::StatusOr<learner::Posterior> ParseStoredSamples(const std::string& samples_json,
                                                      int dimension) {
  const json parsed = json::parse(samples_json, nullptr, /*allow_exceptions=*/false);
  if (!parsed.is_object() || !parsed.contains("alpha") || !parsed.contains("delta") ||
      !parsed.contains("w") || !parsed["alpha"].is_array() ||
      parsed["alpha"].size() != parsed["w"].size() || parsed["delta"].size() != parsed["w"].size())
    return Status::Error("stored posterior samples: expected {alpha, delta, w} of equal length");
  const bool learned_sigma = parsed.contains("sigma");
  if (learned_sigma &&
      (!parsed["sigma"].is_array() || parsed["sigma"].size() != parsed["w"].size()))
    return Status::Error("stored posterior samples: sigma must have one entry per sample");
  learner::Posterior posterior;
  for (size_t m = 0; m < parsed["w"].size(); ++m) {
    const json& w = parsed["w"][m];
    if (!w.is_array() || static_cast<int>(w.size()) != dimension ||
        !parsed["alpha"][m].is_number() || !parsed["delta"][m].is_number())
      return Status::Error("stored posterior sample " + std::to_string(m) + ": expected " +
                           std::to_string(dimension) + " weights and numbers alpha, delta");
    learner::PosteriorSample sample;
    sample.w = learner::Vector(dimension);
    for (int j = 0; j < dimension; ++j) {
      if (!w[j].is_number()) return Status::Error("stored posterior sample: weight not a number");
      sample.w[j] = w[j].get<double>();
    }
    sample.alpha = parsed["alpha"][m].get<double>();
    sample.delta = parsed["delta"][m].get<double>();
    if (learned_sigma) {
      const json& sigma = parsed["sigma"][m];
      if (!sigma.is_number() || !(sigma.get<double>() > 0.0))
        return Status::Error("stored posterior sample " + std::to_string(m) +
                             ": sigma must be a positive number");
      sample.sigma = sigma.get<double>();
    }
    posterior.samples.push_back(std::move(sample));
  }
  return posterior;
}

ParticipantMeasures FactsOf(const store::ParticipantResults& participant) {
  ParticipantMeasures out;
  out.participant_id = participant.id;
  out.label = participant.label;
  out.status = std::string(study::ToString(participant.status));
  out.protocol_version = participant.protocol_version;
  out.condition = participant.condition;
  out.prolific_pid = participant.prolific_pid;
  out.preview = participant.preview;
  out.seconds_to_complete = participant.seconds_to_complete;
  out.median_response_ms = MedianResponseMs(participant);
  out.attention_checks_failed = participant.attention_checks_failed;
  return out;
}

namespace {

// The final posterior of the learning block at `position`: its stored samples (after all its
// answers) when `source` allows, else replayed from the answers of every position.
base::StatusOr<learner::Posterior> FinalPosterior(
    const study::StudyLearner& learner, const store::ParticipantResults& participant,
    const std::vector<store::PosteriorSnapshotRow>& snapshots, PosteriorSource source,
    const Block& block, int position, const std::vector<std::vector<learner::Answer>>& answers) {
  std::optional<learner::Posterior> posterior;
  if (source == PosteriorSource::kStoredOrReplay) {
    for (const auto& snapshot : snapshots) {
      if (snapshot.block_position != position || snapshot.answer_count != block.queries ||
          !snapshot.samples_json)
        continue;
      auto parsed = ParseStoredSamples(*snapshot.samples_json, learner.set().dimension());
      if (!parsed.ok())
        return Status::Error("participant " + std::to_string(participant.id) + ", block '" +
                             block.id + "': " + parsed.status().message());
      posterior = std::move(parsed).value();
    }
  }
  if (posterior) return *std::move(posterior);
  const study::SeedPath path{participant.seed, study::BlockPosition(position)};
  auto start = learner.StartOf(participant.block_order, path, answers);
  if (!start.ok()) return start.status();
  return learner.Replay(study::BlockIndex(participant.block_order[position]), path,
                        answers[position], *start);
}

// The post-survey's Likert answers, by field.
void ReadSurveyAnswers(const study::Protocol& protocol,
                       const store::ParticipantResults& participant, ParticipantMeasures& out) {
  const std::vector<std::string> likert = SurveyLikertFields(protocol);
  for (const auto& response_json : participant.post_surveys_json) {
    const json response = json::parse(response_json, nullptr, false);
    if (!response.is_object()) continue;
    for (const auto& field : likert)
      if (response.contains(field) && response[field].is_number())
        out.survey[field] = response[field].get<double>();
  }
}

}  // namespace

base::StatusOr<ParticipantMeasures> MeasureParticipant(
    const study::Protocol& protocol, const study::StudyLearner& learner,
    const store::ParticipantResults& participant,
    const std::vector<store::PosteriorSnapshotRow>& snapshots, PosteriorSource source) {
  const learner::TrajectorySet& set = learner.set();
  ParticipantMeasures out = FactsOf(participant);
  const int positions = static_cast<int>(participant.block_order.size());
  auto block_at = [&](int position) -> const Block* {
    if (position < 0 || position >= positions) return nullptr;
    const int index = participant.block_order[position];
    if (index < 0 || index >= static_cast<int>(protocol.blocks.size())) return nullptr;
    return &protocol.blocks[index];
  };

  // The answers of each block position, as the learner's (p, q, level).
  std::vector<std::vector<learner::Answer>> answers(positions);
  auto listed = LearnerAnswers(protocol, participant, set);
  if (!listed.ok()) return listed.status();
  for (const LearnerAnswer& a : *listed) answers[a.block_position].push_back(a.answer);
  auto complete = [&](int position) {
    return static_cast<int>(answers[position].size()) == block_at(position)->queries;
  };

  // The validation set: every validation block's answers on that block's scale.
  std::vector<learner::ValidationAnswers> validation;
  bool validation_complete = true;
  for (int position = 0; position < positions; ++position) {
    if (block_at(position)->role != study::BlockRole::kValidation) continue;
    validation_complete &= complete(position);
    validation.push_back(
        {&learner.model(study::BlockIndex(participant.block_order[position])), answers[position]});
  }

  for (int position = 0; position < positions; ++position) {
    const Block& block = *block_at(position);
    if (block.role != study::BlockRole::kLearning) continue;
    if (!validation_complete || validation.empty() || !complete(position)) continue;
    auto posterior =
        FinalPosterior(learner, participant, snapshots, source, block, position, answers);
    if (!posterior.ok()) return posterior.status();
    out.validation_log_likelihood[participant.block_order[position]] =
        learner::ValidationLogLikelihood(set, *posterior, validation);
  }

  for (const auto& [position, rating] : participant.ratings)
    if (block_at(position)) out.rating[participant.block_order[position]] = rating;
  ReadSurveyAnswers(protocol, participant, out);
  return out;
}

base::StatusOr<std::vector<ParticipantMeasures>> MeasureStudy(
    store::Database& db, const study::Protocol& protocol, const study::StudyLearner& learner,
    PosteriorSource source, bool include_incomplete, bool include_previews,
    std::optional<int> protocol_version) {
  auto participants =
      store::LoadParticipantResults(db, protocol.study_id, study::StoredStepKinds());
  if (!participants.ok()) return participants.status();
  std::vector<ParticipantMeasures> measures;
  for (const auto& p : *participants) {
    if (!include_incomplete && p.status != study::ParticipantStatus::kCompleted) continue;
    if (p.preview && !include_previews) continue;
    if (protocol_version && p.protocol_version != *protocol_version) continue;
    auto snapshots = store::PosteriorStore(db).LoadPosteriorSnapshots(p.id);
    if (!snapshots.ok()) return snapshots.status();
    auto measured = MeasureParticipant(protocol, learner, p, *snapshots, source);
    if (!measured.ok()) return measured.status();
    measures.push_back(std::move(measured).value());
  }
  return measures;
}

}  // namespace scalestudy::analysis
