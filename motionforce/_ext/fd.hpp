// motionforce._cstep: finite differences of user functions, in the kernel (issue 11).
//
// Two user surfaces are differentiated numerically by the package: a FunctionConstraint
// (motionforce/constraints/function.py: G, h_t and the drift of the user's h(placement, t))
// and a FunctionMotion (motionforce/constraints/motion.py: the velocity and acceleration of
// the user's placement_fn(t)). The Python classes stay the reference implementation. Here
// the kernel builds the same samples itself, with the same operations in the same order
// (translation offsets; the precomputed rotations E * placement with the translation reset;
// the drift's samples along (nu, 1) with exp6 rotations; the same step rules), calls only
// the user's functions (from C++, with a fresh pinocchio.SE3 for each perturbed sample),
// and adds the weighted samples one by one in the stencil's order, as the Python classes
// do: the two agree to round-off (1e-15; about 1e-10 where h reads the rotation: the same
// rotation products, compiled here and in the pin wheel, differ in the last bits, and the
// drift's second difference amplifies that: tests/test_compiled_kernel.py).
//
// A user output is read when it is a float64 array of the expected shape (or a Python float
// for one value), all finite. Anything else (another type or shape, a NaN, an exception) makes
// terms() return false with no Python error left set: the kernel declines the step
// (CONSTRAINT) and the Python law runs it, which raises the package's error with its
// message (or, for an output it accepts, e.g. a list, computes the step).
//
// The kernel gets its description from motionforce._compiled_step (a dict, through
// Kernel::set_callbacks; see attach()).
#pragma once

#include <pinocchio/spatial.hpp>  // SE3, Motion, exp6
#include <boost/python.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "constraints.hpp"

namespace mf
{
namespace fd
{
namespace bp = boost::python;

// a new reference (or null), released at the end of its scope
struct Owned
{
  PyObject * p;
  explicit Owned(PyObject * o) : p(o) {}
  ~Owned() { Py_XDECREF(p); }
  Owned(const Owned &) = delete;
  Owned & operator=(const Owned &) = delete;
};

// fn(a, t) or fn(a, t, b) (b may be null): a new reference, or null with the error set
inline PyObject * call(PyObject * fn, PyObject * a, double t, PyObject * b = nullptr)
{
  Owned tt(PyFloat_FromDouble(t));
  if (tt.p == nullptr) return nullptr;
  if (a == nullptr) return PyObject_CallFunctionObjArgs(fn, tt.p, nullptr);
  return PyObject_CallFunctionObjArgs(fn, a, tt.p, b, nullptr);
}

// a user output as n finite values (into out): a float64 array of shape (n,), a float when
// n == 1, or (matrix) a float64 array of shape (rows, n / rows) (or (n,) when rows == 1);
// false for anything else, with no Python error left set
inline bool read(PyObject * o, int n, double * out, int rows = 0)
{
  if (o == nullptr) return false;
  if (n == 1 && rows == 0 && PyFloat_Check(o)) {
    out[0] = PyFloat_AsDouble(o);
    return std::isfinite(out[0]);
  }
  Py_buffer view;
  if (PyObject_GetBuffer(o, &view, PyBUF_STRIDES | PyBUF_FORMAT) != 0) {
    PyErr_Clear();
    return false;
  }
  const char * base = static_cast<const char *>(view.buf);
  bool ok = view.itemsize == 8 && view.format != nullptr && std::strcmp(view.format, "d") == 0;
  if (ok && view.ndim == 1 && view.shape[0] == n && (rows == 0 || rows == 1)) {
    for (int i = 0; i < n; ++i)
      out[i] = *reinterpret_cast<const double *>(base + i * view.strides[0]);
  } else if (ok && rows > 0 && view.ndim == 2 && view.shape[0] == rows &&
             view.shape[1] * rows == n) {
    const int cols = n / rows;
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j)
        out[i * cols + j] =
          *reinterpret_cast<const double *>(base + i * view.strides[0] + j * view.strides[1]);
  } else {
    ok = false;
  }
  PyBuffer_Release(&view);
  for (int i = 0; ok && i < n; ++i) ok = std::isfinite(out[i]);
  return ok;
}

inline bp::object item(const bp::dict & d, const char * key)
{
  if (!d.has_key(key)) throw std::invalid_argument(std::string("fd option missing: ") + key);
  return d[key];
}

template <class T>
T get(const bp::dict & d, const char * key)
{
  bp::extract<T> ex(item(d, key));
  if (!ex.check()) throw std::invalid_argument(std::string("fd option of the wrong type: ") + key);
  return ex();
}

// the user function of a FunctionConstraint and its finite differences
// (FunctionConstraint.evaluate, in the same order: h at the placement, the samples of G,
// of h_t and of the drift, then the user's jacobian, time_derivative and drift if given)
class FunctionTerms
{
public:
  int m;
  bool stationary;

  explicit FunctionTerms(const bp::dict & d)
  {
    h_ = item(d, "h");
    jac_ = item(d, "jacobian");
    tdv_ = item(d, "time_derivative");
    drift_ = item(d, "drift");
    m = get<int>(d, "m");
    stationary = get<bool>(d, "stationary");
    const Eigen::VectorXd off = get<Eigen::VectorXd>(d, "offsets");
    const Eigen::VectorXd w = get<Eigen::VectorXd>(d, "weights");
    const Eigen::VectorXd rot = get<Eigen::VectorXd>(d, "rotations");
    const Eigen::VectorXd dk = get<Eigen::VectorXd>(d, "drift_offsets");
    const Eigen::VectorXd dw = get<Eigen::VectorXd>(d, "drift_weights");
    drift_step_ = get<double>(d, "drift_step");
    d2c_ = get<double>(d, "drift_center");
    n_ = static_cast<int>(off.size());
    if (m < 1 || n_ < 1 || w.size() != n_ || rot.size() != 27 * n_ || dk.size() != 4 ||
        dw.size() != 4 || !(drift_step_ > 0.0))
      throw std::invalid_argument("FunctionConstraint: bad finite-difference options");
    off_.assign(off.data(), off.data() + n_);
    w_.assign(w.data(), w.data() + n_);
    for (int i = 0; i < 4; ++i) { dk_[i] = dk[i]; dw_[i] = dw[i]; }
    for (int r = 0; r < 3 * n_; ++r) {
      Mat3 E;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) E(a, b) = rot[9 * r + 3 * a + b];  // row-major
      rot_.push_back(pinocchio::SE3(E, Vec3::Zero()));
    }
    F_.assign(static_cast<size_t>((7 * n_ + 4) * m), 0.0);
  }

  // the terms at X (its Python object `placement`), t and twist nu: h (m), G (m x 6,
  // row-major), h_t (m), c (m); false: decline (no Python error left set)
  bool terms(const pinocchio::SE3 & X, const bp::object & placement, double t, const Vec6 & nu,
             double * h, double * G, double * h_t, double * c)
  {
    bool ok = false;
    try {
      ok = eval(X, placement.ptr(), t, nu, h, G, h_t, c);
    } catch (const bp::error_already_set &) {
      ok = false;
    }
    if (!ok) PyErr_Clear();
    return ok;
  }

private:
  bp::object h_, jac_, tdv_, drift_;
  int n_ = 0;  // points of the first-derivative stencil
  std::vector<double> off_, w_;
  std::vector<pinocchio::SE3> rot_;  // 3 n: exp(off_i [e_j]x), j major
  double drift_step_ = 0.0, d2c_ = 0.0, dk_[4] = {0, 0, 0, 0}, dw_[4] = {0, 0, 0, 0};
  std::vector<double> F_;  // the samples, rows of m

  // h at (P, t) into out (m)
  bool value(PyObject * P, double t, double * out)
  {
    Owned r(call(h_.ptr(), P, t));
    return read(r.p, m, out);
  }

  // h at a perturbed placement (a fresh pinocchio.SE3), into out (m)
  bool sample(const pinocchio::SE3 & Y, double t, double * out)
  {
    bp::object P(Y);
    return value(P.ptr(), t, out);
  }

  bool eval(const pinocchio::SE3 & X, PyObject * P, double t, const Vec6 & nu, double * h,
            double * G, double * h_t, double * c)
  {
    if (!nu.allFinite()) return false;  // Python: as_vector(twist) raises
    if (!value(P, t, h)) return false;
    const bool fd_G = jac_.is_none(), fd_t = !stationary && tdv_.is_none();
    const bool fd_c = drift_.is_none();
    const Vec3 p = X.translation();
    double * F = F_.data();
    int row = 0;
    if (fd_G) {  // FunctionConstraint._jacobian_points
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < n_; ++i) {
          pinocchio::SE3 Y(X.rotation(), p);
          for (int a = 0; a < 3; ++a) Y.translation()[a] = p[a] + (a == j ? off_[i] : 0.0);
          if (!sample(Y, t, F + m * row++)) return false;
        }
      for (const pinocchio::SE3 & E : rot_) {
        pinocchio::SE3 Y = E * X;
        Y.translation() = p;
        if (!sample(Y, t, F + m * row++)) return false;
      }
    }
    const int t0 = row;
    if (fd_t)  // _time_points: the placement itself, at t + off
      for (int i = 0; i < n_; ++i)
        if (!value(P, t + off_[i], F + m * row++)) return false;
    const int d0 = row;
    double hs = 0.0;
    bool drift_points = false;
    if (fd_c) {  // _drift_points
      const double speed2 = nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2] + nu[3] * nu[3] +
                            nu[4] * nu[4] + nu[5] * nu[5] + (stationary ? 0.0 : 1.0);
      if (speed2 != 0.0) {
        drift_points = true;
        hs = drift_step_ / std::sqrt(speed2);
        pinocchio::Motion tw(Vec3::Zero(), Vec3(hs * nu[3], hs * nu[4], hs * nu[5]));
        const pinocchio::SE3 E1 = pinocchio::exp6(tw);
        const pinocchio::SE3 E2 = E1 * E1;
        pinocchio::SE3 Y[4] = {E2.actInv(X), E1.actInv(X), E1 * X, E2 * X};
        const double dt = stationary ? 0.0 : 1.0;
        for (int k = 0; k < 4; ++k) {
          const double s = dk_[k] * hs;
          for (int a = 0; a < 3; ++a) Y[k].translation()[a] = p[a] + s * nu[a];
          if (!sample(Y[k], t + dt * s, F + m * row++)) return false;
        }
      }
    }
    // G, then h_t, then the drift (the user's functions after the samples, as in Python)
    if (fd_G) {  // FunctionConstraint._fd_jacobian
      for (int col = 0; col < 6; ++col)
        for (int r = 0; r < m; ++r) {
          double a = F[(col * n_) * m + r] * w_[0];
          for (int i = 1; i < n_; ++i) a += F[(col * n_ + i) * m + r] * w_[i];
          G[6 * r + col] = a;
        }
    } else {
      Owned o(call(jac_.ptr(), P, t));
      if (!read(o.p, 6 * m, G, m)) return false;
    }
    if (stationary) {
      for (int r = 0; r < m; ++r) h_t[r] = 0.0;
    } else if (fd_t) {  // _fd_time_derivative
      for (int r = 0; r < m; ++r) {
        double a = F[t0 * m + r] * w_[0];
        for (int i = 1; i < n_; ++i) a += F[(t0 + i) * m + r] * w_[i];
        h_t[r] = a;
      }
    } else {
      Owned o(call(tdv_.ptr(), P, t));
      if (!read(o.p, m, h_t)) return false;
    }
    if (!fd_c) {
      bp::object twist(nu);
      Owned o(call(drift_.ptr(), P, t, twist.ptr()));
      if (!read(o.p, m, c)) return false;
    } else if (drift_points) {  // _fd_drift
      const double hs2 = hs * hs;
      for (int r = 0; r < m; ++r) {
        double a = h[r] * d2c_;
        for (int k = 0; k < 4; ++k) a += F[(d0 + k) * m + r] * dw_[k];
        c[r] = a / hs2;
      }
    } else {
      for (int r = 0; r < m; ++r) c[r] = 0.0;
    }
    return true;
  }
};

// a FunctionMotion: the user's placement_fn(t) (and velocity_fn, acceleration_fn if given),
// differentiated as FunctionMotion.state does; the motion of a Moving (constraints.hpp).
// state() cannot fail: a failed call leaves NaN in the state (the Moving's terms are then
// non-finite, so terms() returns false) and sets `failed`.
struct FunctionMotion : Motion
{
  bp::object place, vel, acc;
  double step = 0.0, d2c = 0.0, k[4] = {0, 0, 0, 0}, c1[4] = {0, 0, 0, 0},
         c2[4] = {0, 0, 0, 0};
  mutable bool failed = false;  // the last state() failed

  explicit FunctionMotion(const bp::dict & d)
  {
    place = item(d, "placement");
    vel = item(d, "velocity");
    acc = item(d, "acceleration");
    step = get<double>(d, "step");
    d2c = get<double>(d, "center");
    const Eigen::VectorXd kk = get<Eigen::VectorXd>(d, "offsets");
    const Eigen::VectorXd w1 = get<Eigen::VectorXd>(d, "first");
    const Eigen::VectorXd w2 = get<Eigen::VectorXd>(d, "second");
    if (kk.size() != 4 || w1.size() != 4 || w2.size() != 4 || !(step > 0.0))
      throw std::invalid_argument("FunctionMotion: bad finite-difference options");
    for (int i = 0; i < 4; ++i) { k[i] = kk[i]; c1[i] = w1[i]; c2[i] = w2[i]; }
  }

  void state(double t, MotionState & s) const override
  {
    bool ok = false;
    try {
      ok = eval(t, s);
    } catch (const bp::error_already_set &) {
      ok = false;
    }
    failed = !ok;
    if (!ok) {
      PyErr_Clear();
      const double nan = std::numeric_limits<double>::quiet_NaN();
      s.R.setConstant(nan);
      s.p.setConstant(nan);
      s.vel.setConstant(nan);
      s.acc.setConstant(nan);
    }
  }

private:
  // FunctionMotion.placement: a pinocchio.SE3 with finite values
  bool placement(double t, Mat3 & R, Vec3 & p) const
  {
    Owned r(call(place.ptr(), nullptr, t));
    if (r.p == nullptr) return false;
    bp::extract<const pinocchio::SE3 &> ex(r.p);
    if (!ex.check()) return false;
    const pinocchio::SE3 & M = ex();
    R = M.rotation();
    p = M.translation();
    return R.allFinite() && p.allFinite();
  }

  bool vector(const bp::object & fn, double t, Vec6 & out) const
  {
    Owned r(call(fn.ptr(), nullptr, t));
    return read(r.p, 6, out.data());
  }

  static Vec3 vee_skew(const Mat3 & A)
  {
    return 0.5 * Vec3(A(2, 1) - A(1, 2), A(0, 2) - A(2, 0), A(1, 0) - A(0, 1));
  }

  bool eval(double t, MotionState & s) const
  {
    const double h = step;
    if (vel.is_none()) {  // FunctionMotion._fd_placement
      if (!placement(t, s.R, s.p)) return false;
      Vec3 dp = Vec3::Zero(), ddp = d2c * s.p;
      Mat3 dR = Mat3::Zero(), ddR = d2c * s.R;
      Mat3 R;
      Vec3 p;
      for (int i = 0; i < 4; ++i) {
        if (!placement(t + k[i] * h, R, p)) return false;
        dp = dp + c1[i] * p;
        ddp = ddp + c2[i] * p;
        dR = dR + c1[i] * R;
        ddR = ddR + c2[i] * R;
      }
      const Mat3 RT = s.R.transpose();
      s.vel.head<3>() = dp / h;
      s.vel.tail<3>() = vee_skew(dR * RT) / h;
      s.acc.head<3>() = ddp / (h * h);
      s.acc.tail<3>() = vee_skew(ddR * RT) / (h * h);
      if (!acc.is_none() && !vector(acc, t, s.acc)) return false;
      return true;
    }
    // placement(t), velocity_fn(t), then acceleration_fn(t) or _fd_velocity
    if (!placement(t, s.R, s.p) || !vector(vel, t, s.vel)) return false;
    if (!acc.is_none()) return vector(acc, t, s.acc);
    Vec6 d = Vec6::Zero(), x;
    for (int i = 0; i < 4; ++i) {
      if (!vector(vel, t + k[i] * h, x)) return false;
      d = d + c1[i] * x;
    }
    s.acc = d / h;
    return true;
  }
};

// What a kernel differentiates itself, from the dict `spec` of
// motionforce._compiled_step (kind "function": a FunctionConstraint, the kernel has no
// compiled constraint; kind "motion": the kernel's compiled constraint `con` becomes a
// Moving on the FunctionMotion). m and stationary are the kernel's (checked, updated).
inline void attach(const bp::dict & spec, int m, std::unique_ptr<Constraint> & con,
                   bool & stationary, std::unique_ptr<FunctionTerms> & function,
                   const FunctionMotion *& motion)
{
  const std::string kind = get<std::string>(spec, "kind");
  if (function || motion) throw std::invalid_argument("finite differences already attached");
  if (kind == "function") {
    if (con) throw std::invalid_argument("a FunctionConstraint needs a kernel without program");
    function.reset(new FunctionTerms(spec));
    if (function->m != m) throw std::invalid_argument("the FunctionConstraint's m does not match");
    stationary = function->stationary;
  } else if (kind == "motion") {
    if (!con) throw std::invalid_argument("a Moving on a FunctionMotion needs the inner program");
    std::unique_ptr<FunctionMotion> fm(new FunctionMotion(spec));
    motion = fm.get();
    std::unique_ptr<Moving> mv(new Moving());
    mv->motion = std::move(fm);
    mv->m = con->m;
    mv->stationary = false;
    mv->child = std::move(con);
    con = std::move(mv);
    stationary = false;
  } else {
    throw std::invalid_argument("unknown fd kind: " + kind);
  }
}

} // namespace fd
} // namespace mf
