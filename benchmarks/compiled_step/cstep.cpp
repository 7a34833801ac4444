// Prototype of a compiled control step (issue 5: compute() within 3x of the Pinocchio
// floor): eqn 4.24 for a plane contact (m = 1), a joint reference and a constant normal
// force, on the Python pinocchio.Model passed in through boost.python + eigenpy.
// Built by build.sh; timed and checked against motionforce by bench_compiled_step.py.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>

#include <eigenpy/eigenpy.hpp>
#include <boost/python.hpp>

#include <stdexcept>
#include <vector>

namespace bp = boost::python;
using Eigen::VectorXd;
using Eigen::MatrixXd;
typedef Eigen::Ref<const VectorXd> CRef;
typedef Eigen::Matrix<double, 6, 1> Vec6;
typedef Eigen::Matrix<double, 6, 6> Mat6;

struct PlaneStep
{
  pinocchio::Model model;
  pinocchio::Data data;
  pinocchio::FrameIndex fid;
  Eigen::Vector3d n, nhat, p0;
  double f_des, kf;
  VectorXd kp, kd, ki; // diagonal gains, size nv-1
  int d = -1;          // dependent joint (fixed after first call)
  std::vector<int> ind;
  // work buffers
  MatrixXd J6, Jg;
  VectorXd qdd, accel, u, tau;
  Mat6 Pi;
  Vec6 g;

  PlaneStep(const pinocchio::Model & m, const std::string & frame,
            const Eigen::Vector3d & n_, const Eigen::Vector3d & p0_, double f_des_,
            const VectorXd & kp_, const VectorXd & kd_, const VectorXd & ki_, double kf_)
  : model(m), data(m), n(n_), p0(p0_), f_des(f_des_), kf(kf_), kp(kp_), kd(kd_), ki(ki_)
  {
    if (model.nq != model.nv) throw std::runtime_error("nq != nv not supported");
    if (!model.existFrame(frame)) throw std::runtime_error("unknown frame " + frame);
    fid = model.getFrameId(frame);
    const int nv = model.nv;
    if (kp.size() != nv - 1 || kd.size() != nv - 1 || ki.size() != nv - 1)
      throw std::runtime_error("gains must have size nv-1");
    nhat = n / n.norm();
    J6 = MatrixXd::Zero(6, nv);
    Jg = MatrixXd::Zero(nv, nv - 1);
    qdd.resize(nv); accel.resize(nv); u.resize(nv - 1); tau.resize(nv);
    g.setZero(); g.head<3>() = n;
    Pi = g * g.transpose() / g.squaredNorm();
  }

  void compute(const CRef & q, const CRef & v, const CRef & qD, const CRef & vD,
               const CRef & aD, const CRef & z, const CRef & w_meas, Eigen::Ref<VectorXd> out)
  {
    using namespace pinocchio;
    const int nv = model.nv;
    if (q.size() != nv || v.size() != nv || qD.size() != nv || vD.size() != nv ||
        aD.size() != nv || z.size() != nv - 1 || w_meas.size() != 6 || out.size() != nv)
      throw std::runtime_error("bad input size");

    crba(model, data, q);
    data.M.triangularView<Eigen::StrictlyLower>() =
      data.M.transpose().triangularView<Eigen::StrictlyLower>();
    nonLinearEffects(model, data, q, v);
    forwardKinematics(model, data, q, v, VectorXd::Zero(nv));
    computeJointJacobians(model, data);
    updateFramePlacement(model, data, fid);
    J6.setZero();
    getFrameJacobian(model, data, fid, LOCAL_WORLD_ALIGNED, J6);
    const Motion drift = getFrameClassicalAcceleration(model, data, fid, LOCAL_WORLD_ALIGNED);

    // A = G J6 (G = [n' 0 0 0]), gamma = G drift
    const Eigen::RowVectorXd A = n.transpose() * J6.topRows<3>();
    const double gamma = n.dot(drift.linear());

    if (d < 0) {
      A.cwiseAbs().maxCoeff(&d);
      ind.clear();
      for (int j = 0; j < nv; ++j) if (j != d) ind.push_back(j);
    }
    const double Ad = A[d];

    Jg.setZero();
    accel.setZero();
    for (int k = 0; k < nv - 1; ++k) {
      const int j = ind[k];
      Jg(j, k) = 1.0;
      Jg(d, k) = -A[j] / Ad;
      u[k] = aD[j] + kp[k] * (qD[j] - q[j]) + kd[k] * (vD[j] - v[j]) + ki[k] * z[k];
    }
    accel[d] = -gamma / Ad;
    qdd.noalias() = Jg * u;
    qdd += accel;

    Vec6 wf; wf.setZero(); wf.head<3>() = -f_des * nhat;
    const Vec6 w_des = Pi * wf;
    const Vec6 w = (1.0 + kf) * w_des - kf * (Pi * w_meas);
    out.noalias() = data.M * qdd;
    out += data.nle;
    out.noalias() += J6.transpose() * w;
  }

  VectorXd step(const CRef & q, const CRef & v, const CRef & qD, const CRef & vD,
                const CRef & aD, const CRef & z, const CRef & w_meas)
  {
    compute(q, v, qD, vD, aD, z, w_meas, tau);
    return tau;
  }

  void step_into(const CRef & q, const CRef & v, const CRef & qD, const CRef & vD,
                 const CRef & aD, const CRef & z, const CRef & w_meas, Eigen::Ref<VectorXd> out)
  {
    compute(q, v, qD, vD, aD, z, w_meas, out);
  }

  int dependent() const { return d; }
};

// Pure-C++ floor for reference: the same 7 pinocchio calls, no binding overhead per call.
static void floor_cpp(PlaneStep & s, const CRef & q, const CRef & v)
{
  using namespace pinocchio;
  crba(s.model, s.data, q);
  nonLinearEffects(s.model, s.data, q, v);
  forwardKinematics(s.model, s.data, q, v, VectorXd::Zero(s.model.nv));
  computeJointJacobians(s.model, s.data);
  updateFramePlacement(s.model, s.data, s.fid);
  getFrameJacobian(s.model, s.data, s.fid, LOCAL_WORLD_ALIGNED, s.J6);
  getFrameClassicalAcceleration(s.model, s.data, s.fid, LOCAL_WORLD_ALIGNED);
}

static PlaneStep * make_step(bp::object pymodel, const std::string & frame,
                             const Eigen::Vector3d & n, const Eigen::Vector3d & p0, double f_des,
                             const VectorXd & kp, const VectorXd & kd, const VectorXd & ki, double kf)
{
  bp::extract<const pinocchio::Model &> ex(pymodel);
  if (!ex.check()) throw std::runtime_error("argument is not a pinocchio.Model");
  return new PlaneStep(ex(), frame, n, p0, f_des, kp, kd, ki, kf);
}

BOOST_PYTHON_MODULE(cstep)
{
  eigenpy::enableEigenPy();
  bp::import("pinocchio"); // make sure Model converters are registered
  bp::class_<PlaneStep, boost::noncopyable>("PlaneStep", bp::no_init)
    .def("__init__", bp::make_constructor(&make_step, bp::default_call_policies(),
         (bp::arg("model"), bp::arg("frame"), bp::arg("n"), bp::arg("p0"), bp::arg("f_des"),
          bp::arg("kp"), bp::arg("kd"), bp::arg("ki"), bp::arg("kf"))))
    .def("step", &PlaneStep::step)
    .def("step_into", &PlaneStep::step_into)
    .def("dependent", &PlaneStep::dependent);
  bp::def("floor_cpp", &floor_cpp);
}
