// A participant as the engine holds it between requests, and the cache of loaded participants.
//
// Concurrency: a Session's fields are read and written only under its `mutex`, which serialises
// the participant's requests; the cache's own lock guards the map only and is never held while
// loading or working.
#ifndef SERVER_STUDY_SESSION_H_
#define SERVER_STUDY_SESSION_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "base/status.h"
#include "learner/answer.h"
#include "learner/posterior.h"
#include "store/participant_store.h"
#include "store/posterior_store.h"
#include "study/step_plan.h"
#include "study/study_context.h"

namespace scalestudy::study {

// A learning block's answers so far and the posterior they give (eq. 19), with the answers it
// inherited from its prior block (protocol "prior"; StudyLearner::StartOf), if any.
struct BlockPosterior {
  std::vector<learner::Answer> answers;
  learner::Posterior posterior;
  std::vector<learner::ModelledAnswer> inherited;
};

// An answer that kept the participant on its step (StepFlow::kStay: a quiz's wrong attempt): the
// hash of its whole request and its "response" as JSON text, as the step's kind stores them
// (StepType::LoadTries gives them back).
struct StepTry {
  std::string request_sha256;
  std::string response_json;
};

struct Session {
  std::mutex mutex;    // serialises this participant's requests
  bool stale = false;  // set when a write failed: the next request reloads from the database
  // The protocol version the participant registered under (row.protocol_version): what serves
  // them to the end. Owned by the engine, which outlives its sessions.
  const StudyContext* study = nullptr;
  std::string token_sha256;
  store::ParticipantRow row;
  std::vector<int> block_order;
  std::vector<PlannedStep> plan;
  std::vector<store::StepRow> steps;               // shown so far; the last is current
  std::vector<StepTry> tries;                      // the current step's, oldest first
  std::map<BlockPosition, BlockPosterior> blocks;  // learning blocks' posteriors, lazily

  const store::StepRow& current() const { return steps.back(); }
  int current_index() const { return static_cast<int>(steps.size()) - 1; }
};

// The posterior of the participant's block at `position` from its stored answers, replayed
// with the participant's seed (StudyLearner: bit-identical to the one computed live), from its
// prior block's final posterior when it has one.
base::StatusOr<BlockPosterior> ReplayBlockPosterior(const StudyContext& study,
                                                    const Session& session, BlockPosition position);

class SessionCache {
 public:
  SessionCache(const StudyContext& study, VersionContexts versions)
      : study_(study), versions_(std::move(versions)) {}

  // The participant of `token`, loaded from the database on first use; null for an unknown token
  // (or one of another study). An error only when the database fails.
  base::StatusOr<std::shared_ptr<Session>> Find(std::string_view token);
  // The loaded session of participant `id`, or null when it is not in memory.
  std::shared_ptr<Session> FindLoaded(std::int64_t participant_id);
  // Drops a session: its next request reloads it (or finds no participant).
  void Forget(const std::string& token_sha256);

 private:
  base::StatusOr<std::shared_ptr<Session>> Load(const std::string& token_sha256);

  const StudyContext& study_;  // the current version: the study id
  VersionContexts versions_;
  std::mutex mutex_;                                                    // guards the map only
  std::unordered_map<std::string, std::shared_ptr<Session>> sessions_;  // by token hash
};

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_SESSION_H_
