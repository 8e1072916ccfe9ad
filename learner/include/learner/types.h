// Eigen aliases used throughout the learner.
#ifndef LEARNER_TYPES_H_
#define LEARNER_TYPES_H_

#include <Eigen/Dense>

namespace scalestudy::learner {

using Vector = Eigen::VectorXd;
// Row-major so that one trajectory's features (a row) are contiguous.
using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace scalestudy::learner

#endif  // LEARNER_TYPES_H_
