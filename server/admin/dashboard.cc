#include "admin/dashboard.h"

#include <functional>
#include <nlohmann/json.hpp>
#include <set>

#include "analysis/exclusions.h"
#include "analysis/study_analysis.h"
#include "store/database.h"
#include "store/posterior_store.h"
#include "store/study_results.h"
#include "study/protocol_versions.h"
#include "study/step_plan.h"
#include "study/steps/step_type.h"

namespace scalestudy::admin {
namespace {

using nlohmann::json;
using study::ParticipantStatus;

// The cause goes to the server's log, not into the reply.
base::Status StorageError(const study::StudyContext& study, const base::Status& status) {
  study.Log("storage error (dashboard): " + status.message());
  return base::Status::Unavailable(
      "the study's data could not be read right now; the server's log has the details");
}

template <typename T>
json OrNull(const std::optional<T>& value) {
  return value ? json(*value) : json(nullptr);
}

// started / in_progress / completed / returned as stored; timed_out for a participant neither
// completed nor returned and not seen for kTimedOutAfterSeconds.
std::string ShownStatus(const store::ParticipantResults& p) {
  if (study::IsActive(p.status) && p.idle_seconds >= kTimedOutAfterSeconds) return "timed_out";
  return std::string(study::ToString(p.status));
}

// The exclusion rules of the protocol's analysis plan (previews only without one).
study::ExclusionRules RulesOf(const study::Protocol& protocol) {
  return protocol.analysis ? protocol.analysis->exclusions : study::ExclusionRules{};
}

json KindJson(const std::optional<study::StepKind>& kind) {
  return kind ? json(std::string(study::ToString(*kind))) : json("");
}

json Counts(const std::vector<store::ParticipantResults>& participants,
            const std::vector<std::pair<study::DeletionReason, std::int64_t>>& deletions) {
  // Previews (a preview link's participants) are counted apart, in none of the others.
  json counts = {{"total", 0}, {"timed_out", 0}, {"deleted_by_admin", 0}, {"previews", 0}};
  for (auto status :
       {ParticipantStatus::kStarted, ParticipantStatus::kInProgress, ParticipantStatus::kCompleted,
        ParticipantStatus::kReturned, ParticipantStatus::kWithdrawn})
    counts[std::string(study::ToString(status))] = 0;
  for (const auto& p : participants) {
    const std::string counted = p.preview ? "previews" : ShownStatus(p);
    counts[counted] = counts[counted].get<int>() + 1;
    if (!p.preview) counts["total"] = counts["total"].get<int>() + 1;
  }
  for (const auto& [reason, count] : deletions)
    counts[reason == study::DeletionReason::kWithdrawn ? "withdrawn" : "deleted_by_admin"] = count;
  return counts;
}

// What the participant list and the summary both read: the study's participants and their counts
// by status.
struct StudyState {
  std::vector<store::ParticipantResults> participants;
  json counts;
};

base::StatusOr<StudyState> LoadStudyState(const study::StudyContext& study, store::Database& db) {
  auto participants = store::LoadParticipantResults(db, study.study_id(), study::StoredStepKinds());
  if (!participants.ok()) return StorageError(study, participants.status());
  auto deletions = store::DeletionCounts(db, study.study_id());
  if (!deletions.ok()) return StorageError(study, deletions.status());
  json counts = Counts(*participants, *deletions);
  return StudyState{std::move(participants).value(), std::move(counts)};
}

json JsonArray(const std::string& text) {
  json parsed = json::parse(text, nullptr, false);
  return parsed.is_array() ? parsed : json::array();
}

// The id of the block at `position` of participant `p`'s order ("" past its end).
std::string BlockIdAt(const study::Protocol& protocol, const store::ParticipantResults& p,
                      int position) {
  return position < static_cast<int>(p.block_order.size())
             ? protocol.blocks.at(p.block_order[position]).id
             : std::string();
}

json AnswersJson(const study::Protocol& protocol, const store::ParticipantResults& p) {
  json answers = json::array();
  for (const auto& a : p.answers)
    answers.push_back({{"block_id", BlockIdAt(protocol, p, a.block_position)},
                       {"block_position", a.block_position},
                       {"query_index", a.query_index},
                       {"role", std::string(study::ToString(a.role))},
                       {"feedback", std::string(study::ToString(a.feedback))},
                       {"algorithm", std::string(study::ToString(a.algorithm))},
                       {"trajectory_a", a.trajectory_a},
                       {"trajectory_b", a.trajectory_b},
                       {"value", a.value},
                       {"rt_ms", OrNull(a.rt_ms)},
                       {"moved", OrNull(a.moved)},
                       {"replays", OrNull(a.replays)},
                       {"score", OrNull(a.score)},
                       {"shown_at", a.shown_at},
                       {"received_at", a.received_at}});
  return answers;
}

// The posterior history of each learning block, in the participant's block order.
json LearningBlocksJson(const study::Protocol& protocol, const store::ParticipantResults& p,
                        const std::vector<store::PosteriorSnapshotRow>& snapshots) {
  json blocks = json::array();
  for (int position = 0; position < static_cast<int>(p.block_order.size()); ++position) {
    const study::Block& block = protocol.blocks.at(p.block_order[position]);
    if (block.role != study::BlockRole::kLearning) continue;
    json history = json::array();
    for (const auto& s : snapshots) {
      if (s.block_position != position) continue;
      history.push_back({{"answers", s.answer_count},
                         {"mean_w", JsonArray(s.mean_w_json)},
                         {"sd_w", JsonArray(s.sd_w_json)},
                         {"mean_alpha", s.mean_alpha},
                         {"sd_alpha", s.sd_alpha},
                         {"mean_sigma", s.mean_sigma ? json(*s.mean_sigma) : json(nullptr)},
                         {"sd_sigma", s.sd_sigma ? json(*s.sd_sigma) : json(nullptr)}});
    }
    blocks.push_back({{"block_id", block.id},
                      {"block_position", position},
                      {"feedback", std::string(study::ToString(block.feedback.kind))},
                      {"algorithm", std::string(study::ToString(block.algorithm))},
                      {"queries", block.queries},
                      {"prior", block.prior.empty() ? json(nullptr) : json(block.prior)},
                      {"history", history}});
  }
  return blocks;
}

// The completed participants' measures analysed as `analyze` does: the protocol's exclusion
// rules applied (previews are not measured here), each participant measured under their own
// version, and the versions pooled named, with where their learning differs from the served
// version's (as `analyze` would refuse to pool them).
analysis::StudyAnalysis AnalyseCompleted(
    const study::Protocol& protocol, int served_version,
    std::vector<analysis::ParticipantMeasures> measures,
    const std::function<const study::Protocol&(int)>& protocol_of) {
  std::set<int> versions;
  for (const auto& m : measures) versions.insert(m.protocol_version);
  std::optional<std::string> pooled_difference;
  for (int v : versions)
    if (auto difference = study::LearningDifference(protocol, protocol_of(v));
        difference && !pooled_difference)
      pooled_difference = "versions " + std::to_string(served_version) + " and " +
                          std::to_string(v) + " differ in " + *difference;
  const study::ExclusionRules rules = RulesOf(protocol);
  return analysis::AnalyzeAfterExclusions(protocol, std::move(measures), &rules,
                                          {versions.begin(), versions.end()},
                                          std::move(pooled_difference));
}

}  // namespace

const study::StudyContext& Dashboard::VersionOf(int protocol_version) const {
  if (!versions_ || protocol_version == study_.protocol_version()) return study_;
  auto context = versions_(protocol_version);
  if (context.ok()) return **context;
  study_.Log("dashboard: protocol version " + std::to_string(protocol_version) +
             " shown as the current one: " + context.status().message());
  return study_;
}

// The participant's post-survey responses as stored ({field id: answer}), in the order answered;
// one that is not JSON (never written so) as its text.
json PostSurveyJson(const store::ParticipantResults& p) {
  json out = json::array();
  for (const std::string& text : p.post_surveys_json) {
    json response = json::parse(text, nullptr, false);
    out.push_back(response.is_discarded() ? json(text) : std::move(response));
  }
  return out;
}

base::StatusOr<json> Dashboard::Participants() {
  auto loaded = LoadStudyState(study_, *study_.pool().Acquire());
  if (!loaded.ok()) return loaded.status();
  const StudyState& state = *loaded;
  json rows = json::array();
  for (const auto& p : state.participants) {
    const study::Protocol& protocol = VersionOf(p.protocol_version).protocol();
    json order = json::array();
    for (int index : p.block_order) order.push_back(protocol.blocks.at(index).id);
    rows.push_back(
        {{"id", p.id},
         {"label", OrNull(p.label)},
         {"condition", OrNull(p.condition)},
         {"preview", p.preview},
         {"protocol_version", p.protocol_version},
         {"prolific_pid", OrNull(p.prolific_pid)},
         {"status", ShownStatus(p)},
         {"stored_status", std::string(study::ToString(p.status))},
         {"current_step", p.current_step},
         {"current_kind", KindJson(p.current_kind)},
         {"steps_total", study::PlanSteps(protocol, p.block_order).size()},
         {"created_at", p.created_at},
         {"last_seen_at", p.last_seen_at},
         {"idle_seconds", p.idle_seconds},
         {"completed_at", OrNull(p.completed_at)},
         {"block_order", order},
         {"answers", p.answers.size()},
         {"seconds_to_complete", OrNull(p.seconds_to_complete)},
         {"block_seconds", p.block_seconds},
         {"attention_checks",
          {{"passed", p.attention_checks_passed}, {"failed", p.attention_checks_failed}}}});
  }
  return json{{"study", study_.study_id()},
              {"counts", state.counts},
              {"timed_out_after_seconds", kTimedOutAfterSeconds},
              {"participants", rows}};
}

base::StatusOr<json> Dashboard::Participant(std::int64_t participant_id) {
  std::vector<store::ParticipantResults> found;
  std::vector<store::PosteriorSnapshotRow> snapshots;
  {
    auto db = study_.pool().Acquire();
    auto results = store::LoadParticipantResults(*db, study_.study_id(), study::StoredStepKinds(),
                                                 participant_id);
    if (!results.ok()) return StorageError(study_, results.status());
    if (results->empty()) return base::Status::NotFound("participant", "no such participant");
    auto stored = store::PosteriorStore(*db).LoadPosteriorSnapshots(results->front().id);
    if (!stored.ok()) return StorageError(study_, stored.status());
    found = std::move(results).value();
    snapshots = std::move(stored).value();
  }
  const store::ParticipantResults& p = found.front();
  const study::Protocol& protocol = VersionOf(p.protocol_version).protocol();
  json ratings = json::array();
  for (const auto& [position, rating] : p.ratings)
    ratings.push_back({{"block_id", BlockIdAt(protocol, p, position)}, {"rating", rating}});
  json order = json::array();
  for (int index : p.block_order) order.push_back(protocol.blocks.at(index).id);
  json block_seconds = json::array();  // blocks are answered in order: a prefix of block_order
  for (size_t position = 0; position < p.block_seconds.size(); ++position)
    block_seconds.push_back({{"block_id", BlockIdAt(protocol, p, static_cast<int>(position))},
                             {"seconds", p.block_seconds[position]}});
  json checks = json::array();
  for (const store::AttentionCheckResult& c : p.attention_checks)
    checks.push_back({{"block_id", BlockIdAt(protocol, p, c.block_position)},
                      {"index", c.check_index},
                      {"value", c.value},
                      {"passed", c.passed}});
  return json{{"id", p.id},
              {"label", OrNull(p.label)},
              {"condition", OrNull(p.condition)},
              {"preview", p.preview},
              {"protocol_version", p.protocol_version},
              {"prolific_pid", OrNull(p.prolific_pid)},
              {"status", ShownStatus(p)},
              {"stored_status", std::string(study::ToString(p.status))},
              {"current_step", p.current_step},
              {"current_kind", KindJson(p.current_kind)},
              {"steps_total", study::PlanSteps(protocol, p.block_order).size()},
              {"created_at", p.created_at},
              {"last_seen_at", p.last_seen_at},
              {"idle_seconds", p.idle_seconds},
              {"completed_at", OrNull(p.completed_at)},
              {"seconds_to_complete", OrNull(p.seconds_to_complete)},
              {"block_seconds", block_seconds},
              {"block_order", order},
              {"features", study_.set().feature_names()},
              {"answers", AnswersJson(protocol, p)},
              {"ratings", ratings},
              {"attention_checks",
               {{"passed", p.attention_checks_passed},
                {"failed", p.attention_checks_failed},
                {"checks", checks}}},
              {"post_survey", PostSurveyJson(p)},
              {"learning_blocks", LearningBlocksJson(protocol, p, snapshots)}};
}

base::StatusOr<std::vector<std::string>> Dashboard::ProlificApprovals() {
  std::vector<analysis::ParticipantMeasures> completed;
  {
    auto db = study_.pool().Acquire();
    auto participants =
        store::LoadParticipantResults(*db, study_.study_id(), study::StoredStepKinds());
    if (!participants.ok()) return StorageError(study_, participants.status());
    for (const auto& p : *participants)
      if (p.status == ParticipantStatus::kCompleted && !p.preview && p.prolific_pid)
        completed.push_back(analysis::FactsOf(p));
  }
  const auto kept = analysis::WithoutExcluded(
      completed, analysis::FindExclusions(RulesOf(study_.protocol()), completed));
  std::vector<std::string> ids;
  for (const auto& p : kept) ids.push_back(*p.prolific_pid);
  return ids;
}

base::StatusOr<json> Dashboard::Summary() {
  const study::Protocol& protocol = study_.protocol();
  // Read everything first; the measures are computed after the connection is back in the pool.
  std::vector<analysis::ParticipantMeasures> measures;
  std::vector<std::pair<const store::ParticipantResults*, std::vector<store::PosteriorSnapshotRow>>>
      to_measure;
  StudyState state;
  {
    auto db = study_.pool().Acquire();
    auto loaded = LoadStudyState(study_, *db);
    if (!loaded.ok()) return loaded.status();
    state = std::move(loaded).value();
    for (const auto& p : state.participants) {
      if (p.status != ParticipantStatus::kCompleted || p.preview) continue;
      {
        std::lock_guard lock(cache_mutex_);
        if (auto it = completed_measures_.find(p.id); it != completed_measures_.end()) {
          measures.push_back(it->second);
          continue;
        }
      }
      auto snapshots = store::PosteriorStore(*db).LoadPosteriorSnapshots(p.id);
      if (!snapshots.ok()) return StorageError(study_, snapshots.status());
      to_measure.emplace_back(&p, std::move(snapshots).value());
    }
  }
  for (const auto& [p, snapshots] : to_measure) {
    const study::StudyContext& version = VersionOf(p->protocol_version);
    auto measured =
        analysis::MeasureParticipant(version.protocol(), version.learner(), *p, snapshots,
                                     analysis::PosteriorSource::kStoredOrReplay);
    if (!measured.ok()) {
      study_.Log("dashboard summary of participant " + std::to_string(p->id) + ": " +
                 measured.status().message());
      return base::Status::Internal(
          "the summary could not be computed; the server's log has the details");
    }
    std::lock_guard lock(cache_mutex_);
    completed_measures_.emplace(p->id, *measured);
    measures.push_back(std::move(measured).value());
  }
  analysis::StudyAnalysis analysed = AnalyseCompleted(
      protocol, study_.protocol_version(), std::move(measures),
      [this](int version) -> const study::Protocol& { return VersionOf(version).protocol(); });
  json body = analysis::AnalysisJson(analysed);
  body["counts"] = state.counts;
  return body;
}

}  // namespace scalestudy::admin
