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
  o.magnitudes = get<VectorXd>(d, "magnitudes");
  o.ramp = get<double>(d, "ramp");
  o.fric = get<int>(d, "fric");
  const VectorXd r = get<VectorXd>(d, "r_local");
  if (r.size() != 3) throw std::invalid_argument("r_local must have 3 entries");
  o.r_local = r;
  o.fric_rate = get<double>(d, "fric_rate");
  o.limits = get<VectorXd>(d, "limits");
  return new mf::Kernel(ex(), o, program, m, stationary);
}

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
    .def("step", &mf::Kernel::step_py);
  bp::class_<CompiledConstraint, boost::noncopyable>("CompiledConstraint",
                                                     bp::init<VectorXd>())
    .add_property("dim", &CompiledConstraint::dim)
    .add_property("stationary", &CompiledConstraint::stationary)
    .def("terms", &CompiledConstraint::terms);
}
