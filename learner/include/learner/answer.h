// One recorded answer to a query.
#ifndef LEARNER_ANSWER_H_
#define LEARNER_ANSWER_H_

namespace scalestudy::learner {

// The user was shown trajectories p (first, left, "A") and q (second, right, "B"), indices into
// the TrajectorySet, and answered the slider level with index `level` (see SliderScale).
struct Answer {
  int p = 0;
  int q = 0;
  int level = 0;
};

}  // namespace scalestudy::learner

#endif  // LEARNER_ANSWER_H_
