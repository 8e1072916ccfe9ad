#include "study/session.h"

#include "study/steps/query_tables.h"
#include "study/steps/step_type.h"
#include "study/token.h"

namespace scalestudy::study {

base::StatusOr<BlockPosterior> ReplayBlockPosterior(const StudyContext& study,
                                                    const Session& session,
                                                    BlockPosition position) {
  // Every learning position's stored answers: a block may continue from an earlier one.
  std::vector<std::vector<learner::Answer>> answers(session.block_order.size());
  {
    auto db = study.pool().Acquire();
    auto stored = LoadLearningAnswers(*db, session.row.id);
    if (!stored.ok()) return base::Status::Unavailable(stored.status().message());
    for (const auto& a : *stored) {
      if (a.block_position < 0 || a.block_position >= static_cast<int>(answers.size()))
        return base::Status::Error("a stored answer has an unknown block position");
      const int p = study.set().IndexOf(a.trajectory_a), q = study.set().IndexOf(a.trajectory_b);
      if (p < 0 || q < 0)
        return base::Status::Error("a stored query names a trajectory not in the set");
      answers[static_cast<size_t>(a.block_position)].push_back({p, q, a.level});
    }
  }
  const BlockIndex block_index(session.block_order[position.at()]);
  const SeedPath path{session.row.seed, position};
  auto start = study.learner().StartOf(session.block_order, path, answers);
  if (!start.ok()) return start.status();
  BlockPosterior block;
  block.answers = std::move(answers[position.at()]);
  auto posterior = study.learner().Replay(block_index, path, block.answers, *start);
  if (!posterior.ok()) return posterior.status();
  block.posterior = std::move(posterior).value();
  block.inherited = std::move(start->inherited);
  return block;
}

base::StatusOr<std::shared_ptr<Session>> SessionCache::Find(std::string_view token) {
  if (!LooksLikeToken(token)) return std::shared_ptr<Session>();
  const std::string sha = Sha256Hex(token);
  {
    std::lock_guard lock(mutex_);
    if (auto it = sessions_.find(sha); it != sessions_.end()) return it->second;
  }
  auto loaded = Load(sha);
  if (!loaded.ok() || !*loaded) return loaded;
  std::lock_guard lock(mutex_);
  return sessions_.emplace(sha, *loaded).first->second;  // a concurrent load may have won
}

std::shared_ptr<Session> SessionCache::FindLoaded(std::int64_t participant_id) {
  std::lock_guard lock(mutex_);
  for (const auto& [sha, session] : sessions_)
    if (session->row.id == participant_id) return session;
  return nullptr;
}

void SessionCache::Forget(const std::string& token_sha256) {
  std::lock_guard lock(mutex_);
  sessions_.erase(token_sha256);
}

base::StatusOr<std::shared_ptr<Session>> SessionCache::Load(const std::string& token_sha256) {
  auto session = std::make_shared<Session>();
  session->token_sha256 = token_sha256;
  auto db = study_.pool().Acquire();
  store::ParticipantStore store(*db);
  // The row (with its revision) before the steps: steps newer than the revision read are caught
  // by the revision check of the next request (engine.cc), never the other way round.
  auto row = store.FindParticipantByTokenHash(token_sha256);
  if (!row.ok()) return base::Status::Unavailable(row.status().message());
  if (!row->has_value() || (*row)->study_id != study_.study_id()) return std::shared_ptr<Session>();
  session->row = **row;
  auto version = versions_(session->row.protocol_version);
  if (!version.ok()) return version.status();
  session->study = *version;
  auto order = store.LoadBlockOrder(session->row.id);
  if (!order.ok()) return base::Status::Unavailable(order.status().message());
  session->block_order = *order;
  session->plan = PlanSteps(session->study->protocol(), session->block_order);
  auto steps = store.LoadSteps(session->row.id);
  if (!steps.ok()) return base::Status::Unavailable(steps.status().message());
  session->steps = *steps;
  if (session->steps.empty())
    return base::Status::Error("participant " + std::to_string(session->row.id) + " has no steps");
  for (const store::StepRow& step : session->steps)  // steps.kind is any plain word
    if (!FindStepType(step.kind))
      return base::Status::Error("participant " + std::to_string(session->row.id) + "'s step " +
                                 std::to_string(step.index) + " is of kind '" +
                                 std::string(ToString(step.kind)) +
                                 "', which no step type declares");
  auto tries = StepTypeFor(session->current().kind).LoadTries(*db, session->current().id);
  if (!tries.ok()) return base::Status::Unavailable(tries.status().message());
  session->tries = std::move(tries).value();
  return session;
}

}  // namespace scalestudy::study
