// Matrix types used across the toolkit. Time runs down the rows: a clip of T frames of D values
// is a T x D row-major matrix, so one frame is one contiguous row (as in numpy's (T, D)).
#pragma once

#include <Eigen/Core>

namespace sh::motion {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
// Quaternions are stored (w, x, y, z) everywhere in the toolkit.
using Quat = Eigen::Vector4d;

}  // namespace sh::motion
