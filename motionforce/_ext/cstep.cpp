// motionforce._cstep: the control step of eqn 4.24 for a plane contact, compiled.
//
// Covers the common case of MotionForceController.compute(): a Plane constraint (m = 1),
// 6-D workspace, nq == nv, a joint reference sampled in Python, a constant-direction
// normal force (ConstraintForce), scalar K_F, no force integral, no torque limits, and the
// measured friction compensation of motionforce.friction.MeasuredFriction (issue 13): off,
// J_E' Pi_m omega_c ("all") or J_E' [f_t; r x f_t] ("contact"), with its constraint-force
// part A' lambda low-passed or not (the state y passed in and out). Everything else, and
// any step where the partition must change or is singular, falls back to the Python path,
// which stays the reference implementation (the two agree to round-off; tests check it).
//
// The pinocchio.Model comes from Python through boost.python/eigenpy; the libraries are the
// ones `import pinocchio` loaded, so this module must be imported after pinocchio and built
// against the same pin release (checked at import by motionforce._compiled).
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>

#include <Eigen/Cholesky>
#include <eigenpy/eigenpy.hpp>
#include <boost/python.hpp>

#include "constraints.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace bp = boost::python;
using Eigen::MatrixXd;
using Eigen::VectorXd;
typedef Eigen::Ref<const VectorXd> CRef;
typedef Eigen::Ref<VectorXd> Out;
typedef Eigen::Matrix<double, 6, 1> Vec6;

#ifndef MOTIONFORCE_PIN_VERSION
#define MOTIONFORCE_PIN_VERSION "unknown"
#endif

struct PlaneStep
{
  pinocchio::Model model;
  pinocchio::Data data;
  pinocchio::FrameIndex fid;
  Eigen::Vector3d nhat;
  VectorXd kp, kd, ki; // per independent coordinate, size nv - 1
  double kf, rep_thr, sing_thr;
  // the measured friction compensation: 0 off, 1 "all" (Pi_m w), 2 "contact" ([f_t; r x f_t]
  // with r = R r_local); filtered: A' lambda low-passed (MeasuredFriction.force_cutoff)
  int fric_mode;
  Eigen::Vector3d r_local;
  bool filtered;
  std::vector<int> ind;
  int ind_for = -2;
  MatrixXd J6, Jg;
  VectorXd qdd, accel, u, e, zeros, DiA, Jx;
  Eigen::LLT<MatrixXd> llt;

  PlaneStep(const pinocchio::Model & m, int frame_id, const Eigen::Vector3d & normal,
            const VectorXd & kp_, const VectorXd & kd_, const VectorXd & ki_, double kf_,
            double rep_thr_, double sing_thr_, int fric_mode_,
            const Eigen::Vector3d & contact_point, bool filtered_)
  : model(m), data(m), fid(static_cast<pinocchio::FrameIndex>(frame_id)), kp(kp_), kd(kd_),
    ki(ki_), kf(kf_), rep_thr(rep_thr_), sing_thr(sing_thr_), fric_mode(fric_mode_),
    r_local(contact_point), filtered(filtered_), llt(m.nv)
  {
    if (fric_mode < 0 || fric_mode > 2) throw std::invalid_argument("friction mode 0, 1 or 2");
    const int nv = model.nv;
    if (model.nq != nv) throw std::invalid_argument("the compiled step needs nq == nv");
    if (frame_id < 0 || frame_id >= static_cast<int>(model.nframes))
      throw std::invalid_argument("frame id out of range");
    if (kp.size() != nv - 1 || kd.size() != nv - 1 || ki.size() != nv - 1)
      throw std::invalid_argument("gains must have nv - 1 entries");
    nhat = normal / normal.norm();
    J6 = MatrixXd::Zero(6, nv);
    Jg = MatrixXd::Zero(nv, nv - 1);
    qdd.resize(nv); accel.resize(nv); u.resize(nv - 1); e.resize(nv - 1);
    DiA.resize(nv); Jx.resize(nv);
    zeros = VectorXd::Zero(nv);
  }

  // One control step, the integrals advanced first (forward Euler, as compute() does):
  // Znew = Zprev + dt rate_prev, Wnew = Wprev + dt ferr_prev. Returns the dependent joint
  // used (>= 0); -1: no usable partition here (the Python law re-partitions or reports the
  // singularity); -2: a non-finite input or result (the Python law reports which).
  // y: the friction filter state y_{k-1} in, y_k out (alpha: its coefficient this step).
  int step(const CRef & q, const CRef & v, const CRef & qD, const CRef & vD, const CRef & aD,
           const CRef & Zprev, const CRef & Wprev, const CRef & rate_prev,
           const CRef & ferr_prev, double dt, const CRef & w_meas, double force, int dep,
           Out tau, Out rate, Out ferr, Out Znew, Out Wnew, double alpha, Out y)
  {
    using namespace pinocchio;
    const int nv = model.nv;
    if (q.size() != nv || v.size() != nv || qD.size() != nv || vD.size() != nv ||
        aD.size() != nv || Zprev.size() != nv || rate_prev.size() != nv ||
        Wprev.size() != 6 || ferr_prev.size() != 6 || w_meas.size() != 6 ||
        tau.size() != nv || rate.size() != nv || ferr.size() != 6 || Znew.size() != nv ||
        Wnew.size() != 6 || y.size() != 1)
      throw std::invalid_argument("wrong input sizes");
    if (!q.allFinite() || !v.allFinite() || !w_meas.allFinite() || !qD.allFinite() ||
        !vD.allFinite() || !aD.allFinite() || !std::isfinite(dt) || !std::isfinite(force) ||
        !std::isfinite(alpha) || !std::isfinite(y[0]))
      return -2;
    Znew = Zprev + dt * rate_prev;
    Wnew = Wprev + dt * ferr_prev;
    crba(model, data, q);
    data.M.triangularView<Eigen::StrictlyLower>() =
      data.M.transpose().triangularView<Eigen::StrictlyLower>();
    nonLinearEffects(model, data, q, v);
    forwardKinematics(model, data, q, v, zeros);
    computeJointJacobians(model, data);
    updateFramePlacement(model, data, fid);
    J6.setZero();
    getFrameJacobian(model, data, fid, LOCAL_WORLD_ALIGNED, J6);
    const Motion drift = getFrameClassicalAcceleration(model, data, fid, LOCAL_WORLD_ALIGNED);

    // A = G J6 with G = [n' 0 0 0]; gamma = G drift (the plane has no curvature)
    const Eigen::RowVectorXd A = nhat.transpose() * J6.topRows<3>();
    const double gamma = nhat.dot(drift.linear());
    if (dep < 0 || dep >= nv) A.cwiseAbs().maxCoeff(&dep);
    const double Ad = A[dep];
    const double normA = A.norm();
    // the tests of ConstraintManifold: re-partition and singularity (|G| = 1 here)
    if (!(std::abs(Ad) > 0.0) || normA / std::abs(Ad) > rep_thr) return -1;
    if (J6.norm() / std::abs(Ad) > sing_thr) return -1;
    if (ind_for != dep) {
      ind.clear();
      for (int j = 0; j < nv; ++j) if (j != dep) ind.push_back(j);
      ind_for = dep;
    }
    Jg.setZero();
    accel.setZero();
    for (int k = 0; k < nv - 1; ++k) {
      const int j = ind[k];
      Jg(j, k) = 1.0;
      Jg(dep, k) = -A[j] / Ad;
      e[k] = qD[j] - q[j];
      u[k] = aD[j] + kp[k] * e[k] + kd[k] * (vD[j] - v[j]) + ki[k] * Znew[j];
    }
    accel[dep] = -gamma / Ad;
    qdd.noalias() = Jg * u;
    qdd += accel;

    // desired wrench -f n (ON the surface, already in the force subspace), measured projected
    Vec6 w_des = Vec6::Zero();
    w_des.head<3>() = -force * nhat;
    Vec6 w_proj = Vec6::Zero();
    w_proj.head<3>() = nhat * nhat.dot(w_meas.head<3>());
    Vec6 f = (1.0 + kf) * w_des - kf * w_proj;
    // the friction wrench omega_f: Pi_m w = w - Pi_f w ("all"), or its force f_t with the
    // moment r x f_t about the frame origin ("contact"; Pi_m leaves [f_t; r x f_t] as is)
    Vec6 x = Vec6::Zero();
    if (fric_mode == 1) x = w_meas - w_proj;
    if (fric_mode == 2) {
      x.head<3>() = w_meas.head<3>() - w_proj.head<3>();
      const Eigen::Vector3d r = data.oMf[fid].rotation() * r_local;
      x.tail<3>() = r.cross(Eigen::Vector3d(x.head<3>()));
    }
    f += x;
    tau.noalias() = data.M * qdd;
    tau += data.nle;
    tau.noalias() += J6.transpose() * f;
    if (fric_mode != 0 && filtered) {
      // lambda = (A D^-1 A')^-1 A D^-1 J6' x; tau_c = J6' x - A' (lambda - y_k)
      llt.compute(data.M);
      DiA = A.transpose();
      llt.solveInPlace(DiA);
      Jx.noalias() = J6.transpose() * x;
      const double lambda = DiA.dot(Jx) / A.dot(DiA);
      const double yk = y[0] + alpha * (lambda - y[0]);
      tau.noalias() -= (lambda - yk) * A.transpose();
      y[0] = yk;
    }
    rate.noalias() = Jg * e;
    ferr = w_des - w_proj;
    if (!tau.allFinite()) return -2;
    return dep;
  }
};

static PlaneStep * make_step(bp::object pymodel, int frame_id, const Eigen::Vector3d & normal,
                             const VectorXd & kp, const VectorXd & kd, const VectorXd & ki,
                             double kf, double rep_thr, double sing_thr, int fric_mode,
                             const Eigen::Vector3d & contact_point, bool filtered)
{
  bp::extract<const pinocchio::Model &> ex(pymodel);
  if (!ex.check()) throw std::invalid_argument("model is not a pinocchio.Model");
  return new PlaneStep(ex(), frame_id, normal, kp, kd, ki, kf, rep_thr, sing_thr, fric_mode,
                       contact_point, filtered);
}

// A compiled constraint on its own (its terms at one placement), for the tests that hold it
// together with the Python constraint; G is written row-major into a flat (m * 6) buffer.
struct CompiledConstraint
{
  std::unique_ptr<mf::Constraint> c;
  explicit CompiledConstraint(const VectorXd & program) : c(mf::parse_program(program)) {}
  int dim() const { return c->m; }
  bool stationary() const { return c->stationary; }
  bool terms(const Eigen::Matrix3d & R, const Eigen::Vector3d & p, double t, const Vec6 & nu,
             Out h, Out G, Out h_t, Out drift) const
  {
    const int m = c->m;
    if (h.size() != m || G.size() != 6 * m || h_t.size() != m || drift.size() != m)
      throw std::invalid_argument("wrong output sizes");
    Eigen::Map<mf::GMat> Gm(G.data(), m, 6);
    return c->terms(R, p, t, nu, h, Gm, h_t, drift);
  }
};

BOOST_PYTHON_MODULE(_cstep)
{
  eigenpy::enableEigenPy();
  bp::import("pinocchio");
  bp::scope().attr("PIN_VERSION") = std::string(MOTIONFORCE_PIN_VERSION);
  bp::class_<PlaneStep, boost::noncopyable>("PlaneStep", bp::no_init)
    .def("__init__", bp::make_constructor(&make_step))
    .def("step", &PlaneStep::step);
  bp::class_<CompiledConstraint, boost::noncopyable>("CompiledConstraint",
                                                     bp::init<VectorXd>())
    .add_property("dim", &CompiledConstraint::dim)
    .add_property("stationary", &CompiledConstraint::stationary)
    .def("terms", &CompiledConstraint::terms);
}
