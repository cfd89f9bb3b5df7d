// Eigen aliases used across splatcast::core (one place, as Ceres' eigen.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace splatcast::core {

using Vec3d = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Vec4f = Eigen::Vector4f;
using Mat3d = Eigen::Matrix3d;
using Mat3f = Eigen::Matrix3f;
using Mat34d = Eigen::Matrix<double, 3, 4>;
using Quatd = Eigen::Quaterniond;

}  // namespace splatcast::core
