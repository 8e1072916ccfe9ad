#include "admin/dashboard.h"

#include <nlohmann/json.hpp>
#include <variant>

#include "analysis/study_analysis.h"
#include "store/database.h"
#include "store/study_results.h"
#include "store/study_store.h"
#include "study/step_plan.h"

namespace scalestudy::admin {
namespace {

using nlohmann::json;
using study::ApiResponse;

ApiResponse Error(int status, const std::string& field, const std::string& message) {
  return {status, {{"error", {{"field", field}, {"message", message}}}}};
}

// The cause goes to the server's log, not into the reply.
ApiResponse StorageError(const study::StudyEngine& engine, const base::Status& status) {
  engine.Log("storage error (dashboard): " + status.message());
  return Error(503, "",
               "the study's data could not be read right now; the server's log has the "
               "details");
}

template <typename T>
json OrNull(const std::optional<T>& value) {
  return value ? json(*value) : json(nullptr);
}

// started / in_progress / completed / returned as stored; timed_out for a participant neither
// completed nor returned and not seen for kTimedOutAfterSeconds.
std::string ShownStatus(const store::ParticipantResults& p) {
  if ((p.status == "started" || p.status == "in_progress") &&
      p.idle_seconds >= kTimedOutAfterSeconds)
    return "timed_out";
  return p.status;
}

json Counts(const std::vector<store::ParticipantResults>& participants,
            const std::vector<std::pair<std::string, std::int64_t>>& deletions) {
  json counts = {{"total", participants.size()},
                 {"started", 0},
                 {"in_progress", 0},
                 {"completed", 0},
                 {"returned", 0},
                 {"timed_out", 0},
                 {"withdrawn", 0},
                 {"deleted_by_admin", 0}};
  for (const auto& p : participants) counts[ShownStatus(p)] = counts[ShownStatus(p)].get<int>() + 1;
  for (const auto& [reason, count] : deletions)
    counts[reason == "withdrawn" ? "withdrawn" : "deleted_by_admin"] = count;
  return counts;
}

// What the participant list and the summary both read: the study's participants and their counts
// by status, on a connection of their own.
struct StudyState {
  std::unique_ptr<store::Database> db;
  std::vector<store::ParticipantResults> participants;
  json counts;
};

std::variant<StudyState, ApiResponse> LoadStudyState(const study::StudyEngine& engine,
                                                     std::string_view study_id) {
  if (study_id != engine.protocol().study_id) return Error(404, "study", "no such study");
  auto db = store::Database::Open(engine.database_path(), {.create = false});
  if (!db.ok()) return StorageError(engine, db.status());
  auto participants = store::LoadParticipantResults(**db, engine.protocol().study_id);
  if (!participants.ok()) return StorageError(engine, participants.status());
  auto deletions = store::DeletionCounts(**db, engine.protocol().study_id);
  if (!deletions.ok()) return StorageError(engine, deletions.status());
  json counts = Counts(*participants, *deletions);
  return StudyState{std::move(db).value(), std::move(participants).value(), std::move(counts)};
}

json JsonArray(const std::string& text) {
  json parsed = json::parse(text, nullptr, false);
  return parsed.is_array() ? parsed : json::array();
}

}  // namespace

ApiResponse Dashboard::Participants(std::string_view study_id) {
  auto loaded = LoadStudyState(engine_, study_id);
  if (auto* error = std::get_if<ApiResponse>(&loaded)) return *error;
  StudyState& state = std::get<StudyState>(loaded);
  const study::Protocol& protocol = engine_.protocol();
  json rows = json::array();
  for (const auto& p : state.participants) {
    json order = json::array();
    for (int index : p.block_order) order.push_back(protocol.blocks.at(index).id);
    rows.push_back({{"id", p.id},
                    {"label", OrNull(p.label)},
                    {"prolific_pid", OrNull(p.prolific_pid)},
                    {"status", ShownStatus(p)},
                    {"stored_status", p.status},
                    {"current_step", p.current_step},
                    {"current_kind", p.current_kind},
                    {"steps_total", study::PlanSteps(protocol, p.block_order).size()},
                    {"created_at", p.created_at},
                    {"last_seen_at", p.last_seen_at},
                    {"idle_seconds", p.idle_seconds},
                    {"completed_at", OrNull(p.completed_at)},
                    {"block_order", order},
                    {"answers", p.answers.size()}});
  }
  return {200,
          {{"study", protocol.study_id},
           {"counts", state.counts},
           {"timed_out_after_seconds", kTimedOutAfterSeconds},
           {"participants", rows}}};
}

ApiResponse Dashboard::Participant(std::string_view study_id, std::int64_t participant_id) {
  const study::Protocol& protocol = engine_.protocol();
  if (study_id != protocol.study_id) return Error(404, "study", "no such study");
  auto db = store::Database::Open(engine_.database_path(), {.create = false});
  if (!db.ok()) return StorageError(engine_, db.status());
  auto found = store::LoadParticipantResults(**db, protocol.study_id, participant_id);
  if (!found.ok()) return StorageError(engine_, found.status());
  if (found->empty()) return Error(404, "participant", "no such participant");
  const store::ParticipantResults& p = found->front();
  auto snapshots = store::StudyStore(**db).LoadPosteriorSnapshots(p.id);
  if (!snapshots.ok()) return StorageError(engine_, snapshots.status());
  auto block_id = [&](int position) {
    return position < static_cast<int>(p.block_order.size())
               ? protocol.blocks.at(p.block_order[position]).id
               : std::string();
  };

  json answers = json::array();
  for (const auto& a : p.answers)
    answers.push_back({{"block_id", block_id(a.block_position)},
                       {"block_position", a.block_position},
                       {"query_index", a.query_index},
                       {"role", a.role},
                       {"feedback", a.feedback},
                       {"algorithm", a.algorithm},
                       {"trajectory_a", a.trajectory_a},
                       {"trajectory_b", a.trajectory_b},
                       {"value", a.value},
                       {"rt_ms", OrNull(a.rt_ms)},
                       {"moved", OrNull(a.moved)},
                       {"replays", OrNull(a.replays)},
                       {"score", OrNull(a.score)},
                       {"shown_at", a.shown_at},
                       {"received_at", a.received_at}});
  json ratings = json::array();
  for (const auto& [position, rating] : p.ratings)
    ratings.push_back({{"block_id", block_id(position)}, {"rating", rating}});

  // Posterior history per learning block, in the participant's block order.
  json blocks = json::array();
  for (int position = 0; position < static_cast<int>(p.block_order.size()); ++position) {
    const study::Block& block = protocol.blocks.at(p.block_order[position]);
    if (block.role != study::Block::Role::kLearning) continue;
    json history = json::array();
    for (const auto& s : *snapshots) {
      if (s.block_position != position) continue;
      history.push_back({{"answers", s.answer_count},
                         {"mean_w", JsonArray(s.mean_w_json)},
                         {"sd_w", JsonArray(s.sd_w_json)},
                         {"mean_alpha", s.mean_alpha},
                         {"sd_alpha", s.sd_alpha}});
    }
    blocks.push_back(
        {{"block_id", block.id},
         {"block_position", position},
         {"feedback",
          block.feedback.kind == study::FeedbackType::Kind::kScale ? "scale" : "soft_choice"},
         {"algorithm", learner::ToString(block.algorithm)},
         {"queries", block.queries},
         {"history", history}});
  }
  json order = json::array();
  for (int index : p.block_order) order.push_back(protocol.blocks.at(index).id);
  return {200,
          {{"id", p.id},
           {"label", OrNull(p.label)},
           {"prolific_pid", OrNull(p.prolific_pid)},
           {"status", ShownStatus(p)},
           {"current_step", p.current_step},
           {"current_kind", p.current_kind},
           {"steps_total", study::PlanSteps(protocol, p.block_order).size()},
           {"created_at", p.created_at},
           {"last_seen_at", p.last_seen_at},
           {"completed_at", OrNull(p.completed_at)},
           {"block_order", order},
           {"features", engine_.set().feature_names()},
           {"answers", answers},
           {"ratings", ratings},
           {"learning_blocks", blocks}}};
}

ApiResponse Dashboard::Summary(std::string_view study_id) {
  auto loaded = LoadStudyState(engine_, study_id);
  if (auto* error = std::get_if<ApiResponse>(&loaded)) return *error;
  StudyState& state = std::get<StudyState>(loaded);
  const study::Protocol& protocol = engine_.protocol();
  std::vector<analysis::ParticipantMeasures> measures;
  for (const auto& p : state.participants) {
    if (p.status != "completed") continue;
    {
      std::lock_guard lock(cache_mutex_);
      if (auto it = completed_measures_.find(p.id); it != completed_measures_.end()) {
        measures.push_back(it->second);
        continue;
      }
    }
    auto snapshots = store::StudyStore(*state.db).LoadPosteriorSnapshots(p.id);
    if (!snapshots.ok()) return StorageError(engine_, snapshots.status());
    auto measured = analysis::MeasureParticipant(protocol, engine_.learner(), p, *snapshots,
                                                 analysis::PosteriorSource::kStoredOrReplay);
    if (!measured.ok()) {
      engine_.Log("dashboard summary of participant " + std::to_string(p.id) + ": " +
                  measured.status().message());
      return Error(500, "", "the summary could not be computed; the server's log has the details");
    }
    std::lock_guard lock(cache_mutex_);
    completed_measures_.emplace(p.id, *measured);
    measures.push_back(std::move(measured).value());
  }
  json body = analysis::AnalysisJson(analysis::Analyze(protocol, std::move(measures)));
  body["counts"] = state.counts;
  return {200, body};
}

}  // namespace scalestudy::admin
