// motionforce._cstep: the compiled control law (issue 11).
//
// kernel.hpp holds the law (one Kernel per controller), constraints.hpp the built-in
// constraints. This file is the Python binding only.
//
// The pinocchio.Model comes from Python through boost.python/eigenpy; the libraries are the
// ones `import pinocchio` loaded, so this module must be imported after pinocchio and built
// against the same pin release (checked at import by motionforce._compiled).
#include <eigenpy/eigenpy.hpp>
#include <boost/python.hpp>

#include "kernel.hpp"
#include "plant.hpp"

namespace bp = boost::python;
using Eigen::VectorXd;
typedef Eigen::Ref<VectorXd> Out;
typedef Eigen::Matrix<double, 6, 1> Vec6;

#ifndef MOTIONFORCE_PIN_VERSION
#define MOTIONFORCE_PIN_VERSION "unknown"
#endif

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

template <class T>
static T get(const bp::dict & d, const char * key)
{
  if (!d.has_key(key)) throw std::invalid_argument(std::string("kernel option missing: ") + key);
  bp::extract<T> ex(d[key]);
  if (!ex.check()) throw std::invalid_argument(std::string("kernel option of the wrong type: ") + key);
  return ex();
}

// the kernel of one controller; `options` is the dict written by
// motionforce._compiled_step.make_compiled_step (its keys are the fields of mf::Options)
static mf::Kernel * make_kernel(bp::object pymodel, bp::dict d, const VectorXd & program,
                                int m, bool stationary)
{
  bp::extract<const pinocchio::Model &> ex(pymodel);
  if (!ex.check()) throw std::invalid_argument("model is not a pinocchio.Model");
  mf::Options o;
  o.frame = get<int>(d, "frame");
  o.m = get<int>(d, "m");
  o.k = get<int>(d, "k");
  const VectorXd rows = get<VectorXd>(d, "rows");
  for (int i = 0; i < rows.size(); ++i) o.rows.push_back(static_cast<int>(rows[i]));
  o.kp = get<VectorXd>(d, "kp");
  o.kd = get<VectorXd>(d, "kd");
  o.ki = get<VectorXd>(d, "ki");
  o.kf_scalar = get<bool>(d, "kf_scalar");
  o.kf = get<VectorXd>(d, "kf");
  o.kfi = get<VectorXd>(d, "kfi");
  o.kfi_limit = get<double>(d, "kfi_limit");
  o.rep_thr = get<double>(d, "rep_thr");
  o.sing_thr = get<double>(d, "sing_thr");
  o.auto_rep = get<bool>(d, "auto_rep");
  o.force = get<int>(d, "force");
  if (o.force < mf::ZERO_FORCE || o.force > mf::FORCE_FUNCTION)
    throw std::invalid_argument("force must be 0 (zero), 1 (ConstraintForce), 2 (callback) or 3 (function)");
  o.magnitudes = get<VectorXd>(d, "magnitudes");
  o.ramp = get<double>(d, "ramp");
  o.fric = get<int>(d, "fric");
  const VectorXd r = get<VectorXd>(d, "r_local");
  if (r.size() != 3) throw std::invalid_argument("r_local must have 3 entries");
  o.r_local = r;
  o.fric_rate = get<double>(d, "fric_rate");
  o.limits = get<VectorXd>(d, "limits");
  o.frozen = get<bool>(d, "frozen");
  return new mf::Kernel(ex(), o, program, m, stationary);
}

// ---- the compiled plant and the Simulator's RK4 step (plant.hpp)

// the plant of one Simulator; `options` is the dict of ContactDynamics.kernel_options()
static mf::Plant * make_plant(bp::object pymodel, bp::dict d, const VectorXd & program)
{
  bp::extract<const pinocchio::Model &> ex(pymodel);
  if (!ex.check()) throw std::invalid_argument("model is not a pinocchio.Model");
  mf::PlantOptions o;
  o.frame = get<int>(d, "frame");
  const VectorXd rows = get<VectorXd>(d, "rows");
  for (int i = 0; i < rows.size(); ++i) o.rows.push_back(static_cast<int>(rows[i]));
  o.baumgarte = get<double>(d, "baumgarte");
  o.compliant = get<bool>(d, "compliant");
  o.stiffness = get<double>(d, "stiffness");
  o.damping = get<double>(d, "damping");
  const VectorXd uni = get<VectorXd>(d, "unilateral");
  for (int i = 0; i < uni.size(); ++i) o.unilateral.push_back(uni[i] != 0.0 ? 1 : 0);
  o.friction = get<bool>(d, "friction");
  o.mu = get<double>(d, "mu");
  o.viscous = get<double>(d, "viscous");
  o.slip = get<double>(d, "slip_velocity");
  o.effort = get<VectorXd>(d, "effort");
  o.clip = get<bool>(d, "clip");
  o.pull_tol = get<double>(d, "pull_tolerance");
  o.res_lim = get<double>(d, "residual_limit");
  return new mf::Plant(ex(), o, program);
}

// the plant solved for tau = tau_free + B omega_c (use_gain false: B = 0); 0 or a code < 0
static int plant_solve(mf::Plant & p, double t, const VectorXd & q, const VectorXd & v,
                       const VectorXd & tau_free, const mf::RMat & B, bool use_gain)
{
  if (q.size() != p.nq_() || v.size() != p.dof() || tau_free.size() != p.dof() ||
      (use_gain && (B.rows() != p.dof() || B.cols() != p.workspace_dim())))
    throw std::invalid_argument("wrong input sizes");
  if (!p.terms(t, q, v)) return mf::PLANT_UNDEFINED;
  return p.solve(tau_free, use_gain ? &B : nullptr) ? 0 : mf::PLANT_SINGULAR;
}
static VectorXd plant_qdd(const mf::Plant & p) { return p.qdd; }
static VectorXd plant_lam(const mf::Plant & p) { return p.lam; }
static VectorXd plant_wrench(const mf::Plant & p) { return p.wrench; }
static VectorXd plant_tau(const mf::Plant & p) { return p.tau; }

// a Stage that keeps its kernel and plant (Python objects) alive
struct PyStage : mf::Stage
{
  bp::object kernel_obj, plant_obj;
  PyStage(bp::object k, bp::object p, bool check)
  : mf::Stage(bp::extract<mf::Kernel &>(k)(), bp::extract<mf::Plant &>(p)(), check),
    kernel_obj(k), plant_obj(p)
  {
  }
};

BOOST_PYTHON_MODULE(_cstep)
{
  eigenpy::enableEigenPy();
  bp::import("pinocchio");
  bp::scope().attr("PIN_VERSION") = std::string(MOTIONFORCE_PIN_VERSION);
  bp::class_<mf::Kernel, boost::noncopyable>("Kernel", bp::no_init)
    .def("__init__", bp::make_constructor(&make_kernel))
    .def("size", &mf::Kernel::size)
    .def("layout", &mf::Kernel::layout)
    .def("attach", &mf::Kernel::attach)
    .def("set_callbacks", &mf::Kernel::set_callbacks)
    .def("set_force_function", &mf::Kernel::set_force_function)
    .def("step", &mf::Kernel::step_py);
  bp::class_<CompiledConstraint, boost::noncopyable>("CompiledConstraint",
                                                     bp::init<VectorXd>())
    .add_property("dim", &CompiledConstraint::dim)
    .add_property("stationary", &CompiledConstraint::stationary)
    .def("terms", &CompiledConstraint::terms);
  bp::class_<mf::Plant, boost::noncopyable>("Plant", bp::no_init)
    .def("__init__", bp::make_constructor(&make_plant))
    .def("solve", &plant_solve)
    .def("qdd", &plant_qdd)
    .def("lam", &plant_lam)
    .def("wrench", &plant_wrench)
    .def("tau", &plant_tau)
    .def("check_fails", &mf::Plant::check_fails)
    .def("soft_rows", &mf::Plant::soft_rows)
    .def("hold", &mf::Plant::hold);
  bp::class_<PyStage, boost::noncopyable>("Stage", bp::init<bp::object, bp::object, bool>())
    .def("size", &PyStage::size)
    .def("layout", &PyStage::layout)
    .def("attach", &PyStage::attach)
    .def("rk4", &PyStage::rk4)
    .def("put_sample", &PyStage::put_sample)
    .def("bind_log", &PyStage::bind_log);
}
