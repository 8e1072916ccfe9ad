// What the experimenters' dashboard (/admin) shows, as JSON for its page: the participants and
// their progress, one participant's answers and posterior history, and the study-wide measures
// (the paper's validation log-likelihood and ratings per condition, from analysis/). Reads only,
// on its own connections; safe while participants answer.
#ifndef SERVER_ADMIN_DASHBOARD_H_
#define SERVER_ADMIN_DASHBOARD_H_

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

#include "analysis/study_measures.h"
#include "study/engine.h"

namespace scalestudy::admin {

// A participant not completed and not seen for this long is shown as timed out.
inline constexpr std::int64_t kTimedOutAfterSeconds = 30 * 60;

class Dashboard {
 public:
  // Holds a reference to `engine` (its protocol, trajectory set and learner), which must outlive
  // the dashboard. Thread-safe.
  explicit Dashboard(const study::StudyEngine& engine) : engine_(engine) {}

  // GET /api/admin/studies/{study}/participants: every participant's status, step, last seen,
  // block order and answer count, and the counts by status (withdrawn and deleted included).
  study::ApiResponse Participants(std::string_view study_id);
  // GET /api/admin/studies/{study}/participants/{id}: the answers with their timings, ratings,
  // and for each learning block the posterior mean and standard deviation of every feature
  // weight (and alpha) after each answer.
  study::ApiResponse Participant(std::string_view study_id, std::int64_t participant_id);
  // GET /api/admin/studies/{study}/summary: the analysis of the completed participants
  // (analysis::AnalysisJson) and the counts by status.
  study::ApiResponse Summary(std::string_view study_id);

 private:
  const study::StudyEngine& engine_;
  // Completed participants' measures never change: computed once (a deleted participant's entry
  // is simply no longer asked for).
  std::mutex cache_mutex_;
  std::map<std::int64_t, analysis::ParticipantMeasures> completed_measures_;
};

}  // namespace scalestudy::admin

#endif  // SERVER_ADMIN_DASHBOARD_H_
