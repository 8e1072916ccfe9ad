// The paper's pilot procedure for the noise level sigma (appendix, "Choice of sigma in the User
// Studies"): for each candidate sigma, one posterior per participant learned from all of the
// participant's learning answers together (every block's answers under its own feedback model at
// that sigma, eq. 19 as one product), and the validation answers scored under the same sigma
// (section 6's log P(D_val | D)); the sigma with the highest sum over the participants is kept.
#ifndef SERVER_ANALYSIS_SIGMA_FIT_H_
#define SERVER_ANALYSIS_SIGMA_FIT_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "learner/posterior.h"
#include "learner/trajectory_set.h"
#include "store/study_results.h"
#include "study/protocol.h"

namespace scalestudy::analysis {

// "FROM:TO:STEP" (e.g. "0.05:1.00:0.05"): FROM, FROM + STEP, ... up to TO (within STEP / 1000),
// each in the learner's sigma range [0.001, 100], at most 1000 values; an error names the part.
base::StatusOr<std::vector<double>> ParseSigmaGrid(std::string_view text);

struct SigmaFitPoint {
  double sigma = 0.0;
  double log_likelihood = 0.0;  // summed over the participants
};

struct SigmaFit {
  std::vector<SigmaFitPoint> curve;  // in the grid's order
  double best_sigma = 0.0;           // the argmax (the first of equal ones)
  int participants = 0;              // those with learning and validation answers
};

// The fit over `participants` (completed ones: every block answered). Posteriors use `sampler`
// and a seed derived from each participant's seed and the candidate's index, so the fit is
// reproducible. An error when no participant has both learning and validation answers.
base::StatusOr<SigmaFit> FitSigma(const study::Protocol& protocol,
                                  const learner::TrajectorySet& set,
                                  const std::vector<store::ParticipantResults>& participants,
                                  const std::vector<double>& sigmas,
                                  const learner::SamplerOptions& sampler);

// The curve as a standalone SVG bar chart (one bar per sigma, the best one marked in its label).
std::string SigmaFitSvg(const SigmaFit& fit);

}  // namespace scalestudy::analysis

#endif  // SERVER_ANALYSIS_SIGMA_FIT_H_
