// motionforce._cstep: the Pinocchio terms of one (q, v), computed once per step, shared by
// the control law (kernel.hpp) and the plant (plant.hpp): what RobotState.update computes in
// Python (crba made symmetric, nonLinearEffects, forward kinematics with zero acceleration,
// the joint Jacobians, the frame placement, its LOCAL_WORLD_ALIGNED Jacobian J6, the
// classical drift Jdot v and the twist nu = J6 v).
#pragma once

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>

namespace mf
{
template <class Q, class V>
inline void pinocchio_terms(const pinocchio::Model & model, pinocchio::Data & data,
                            pinocchio::FrameIndex fid, const Q & q, const V & v,
                            const Eigen::VectorXd & zeros, Eigen::MatrixXd & J6,
                            Eigen::Matrix<double, 6, 1> & drift6, Eigen::Matrix<double, 6, 1> & nu)
{
  using namespace pinocchio;
  crba(model, data, q);
  data.M.triangularView<Eigen::StrictlyLower>() =
    data.M.transpose().triangularView<Eigen::StrictlyLower>();
  nonLinearEffects(model, data, q, v);
  forwardKinematics(model, data, q, v, zeros);
  computeJointJacobians(model, data);
  updateFramePlacement(model, data, fid);
  J6.setZero();
  getFrameJacobian(model, data, fid, LOCAL_WORLD_ALIGNED, J6);
  const pinocchio::Motion a6 = getFrameClassicalAcceleration(model, data, fid, LOCAL_WORLD_ALIGNED);
  drift6.head<3>() = a6.linear();
  drift6.tail<3>() = a6.angular();
  nu.noalias() = J6 * v;
}
} // namespace mf
