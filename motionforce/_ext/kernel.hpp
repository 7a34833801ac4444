// motionforce._cstep: the whole control law of eqn 4.24, compiled (issue 11).
//
// One Kernel per MotionForceController computes, in one call, what the Python law
// (MotionForceController._evaluate and compute(), the reference implementation) computes:
// the Pinocchio terms once (crba, nonLinearEffects, forward kinematics with zero
// acceleration, the joint Jacobians, the frame placement, Jacobian and classical drift),
// the constraint terms (a compiled constraint of constraints.hpp, the finite differences of
// a FunctionConstraint or FunctionMotion in fd.hpp, or the Python constraint called back),
// the partition with the manifold's hysteresis rule, J_g, gbar, the drift, Pi_f, the
// motion law u, the desired wrench (ConstraintForce and ZeroForce compiled, any
// other reference called back), scalar or vector K_F, the force integral with its clamp,
// the measured friction compensation (MeasuredFriction, low-passed or not), the torque
// limits' saturation rule, and every field of ControlOutput and ManifoldState.
//
// Memory: one float64 numpy buffer, owned by Python (motionforce._compiled_step), holds the
// inputs the callbacks read, their outputs, the controller's state (integrals, the previous
// call, the friction filter, the partition) and every output; layout() names its sections.
// Nothing is allocated per step.
//
// A step returns a code: >= 0 success; < 0 the kernel declines and nothing (state, buffer
// state section) has changed; the caller then runs the Python law, which raises the
// package's error with its message (or, for a step the kernel does not cover, computes it).
#pragma once

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <boost/python.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "constraints.hpp"
#include "fd.hpp"
#include "terms.hpp"

namespace mf
{
namespace bp = boost::python;
using Eigen::MatrixXd;
using Eigen::VectorXd;
typedef Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> RMat;
typedef Eigen::Map<RMat> RMap;
typedef Eigen::Map<VectorXd> VMap;

enum Decline
{
  NON_FINITE = -1,   // a non-finite input or result
  PARTITION = -2,    // no usable partition (rank-deficient A or singular A2)
  TIME_BACK = -3,    // compute() called at an earlier time than the previous call
  CONSTRAINT = -4,   // the constraint is undefined here, or a callback raised
  WORKSPACE = -5,    // the constraint uses coordinates outside the workspace
  OVERFLOW_ = -6,    // the integral state overflows
  BAD_INPUT = -7,    // an input of the wrong type or size
};

// the float64 buffer of `total` values a kernel or a stage works in: a writable contiguous
// numpy array, held in `view` (released by the owner); throws for anything else
inline double * attach_buffer(PyObject * o, Py_buffer & view, int total)
{
  if (PyObject_GetBuffer(o, &view, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0)
    boost::python::throw_error_already_set();
  if (view.len != static_cast<Py_ssize_t>(sizeof(double)) * total || view.itemsize != 8 ||
      view.format == nullptr || std::string(view.format) != "d") {
    PyBuffer_Release(&view);
    throw std::invalid_argument("the buffer must be a contiguous float64 array of size()");
  }
  return static_cast<double *>(view.buf);
}

// a contiguous float64 vector of length n from a Python object (the buffer protocol), held
// for the duration of a call; ok is false for anything else (no exception is left set)
struct Input
{
  Py_buffer view;
  bool held = false, ok = false;
  Input(PyObject * o, int n)
  {
    if (PyObject_GetBuffer(o, &view, PyBUF_ND | PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) != 0) {
      PyErr_Clear();
      return;
    }
    held = true;
    ok = view.ndim == 1 && view.shape[0] == n && view.itemsize == 8 && view.format != nullptr &&
         view.format[0] == 'd' && view.format[1] == '\0';
  }
  ~Input()
  {
    if (held) PyBuffer_Release(&view);
  }
  Eigen::Map<const Eigen::VectorXd> map() const
  {
    return Eigen::Map<const Eigen::VectorXd>(static_cast<const double *>(view.buf), view.shape[0]);
  }
};

enum Force
{
  ZERO_FORCE = 0,
  CONSTRAINT_FORCE = 1,
  FORCE_CALLBACK = 2,
  FORCE_FUNCTION = 3,  // a WrenchFunction: its user function called directly
};

// the configuration of a kernel, in the order of Kernel::Kernel's `cfg` vector (written by
// motionforce._compiled_step.make_compiled_step)
struct Options
{
  int frame, m, k;
  std::vector<int> rows;        // workspace rows among the 6 twist axes (k)
  VectorXd kp, kd, ki;          // (l,)
  bool kf_scalar;
  VectorXd kf, kfi;             // (k,)
  double kfi_limit;             // inf: no clamp
  double rep_thr, sing_thr;
  bool auto_rep;
  int force;                    // Force
  VectorXd magnitudes;          // ConstraintForce (1 or m)
  double ramp;                  // ConstraintForce ramp time, s
  int fric;                     // 0 off, 1 "all" (Pi_m w), 2 "contact" ([f_m; r x f_m])
  Eigen::Vector3d r_local;      // MeasuredFriction.contact_point (frame axes), m
  double fric_rate;             // 2 pi force_cutoff (1/s); <= 0: not low-passed
  VectorXd limits;              // effort limits (nv,); empty: none
  bool frozen = false;          // surface_motion_terms=False: the frozen-surface drift
};

class Kernel
{
public:
  // the sections of the buffer, in layout order
  enum Sec
  {
    S_R,
    S_p,
    S_nu,
    S_h,
    S_G,
    S_h_t,
    S_drift,
    S_G_w,
    S_w_raw,
    S_Z_in,
    S_W_in,
    S_q_in,
    S_v_in,
    S_t_prev,
    S_has_last,
    S_sat_prev,
    S_Z,
    S_W,
    S_rate,
    S_ferr,
    S_tf,
    S_has_y,
    S_y,
    S_dep,
    S_tau,
    S_tau_free,
    S_gain,
    S_e,
    S_e_dot,
    S_z,
    S_u,
    S_qdd,
    S_w_des,
    S_rate_out,
    S_ferr_out,
    S_tau_motion,
    S_sat,
    S_A,
    S_gamma,
    S_grad_g,
    S_J_g,
    S_gbar,
    S_accel,
    S_J_E,
    S_Pi_f,
    S_cond,
    S_repartitioned,
    S_L,
    S_alpha,
    S_Z_used,
    S_W_used,
    S_leak,
    N_SECTIONS
  };

private:
  struct Section
  {
    std::string name;
    int off, rows, cols;
  };

public:
  Kernel(const pinocchio::Model & model_, const Options & o, const VectorXd & program,
         int m_python, bool stationary_python)
  : model(model_), data(model_), opt(o)
  {
    nq = model.nq;
    nv = model.nv;
    if (opt.frame < 0 || opt.frame >= static_cast<int>(model.nframes))
      throw std::invalid_argument("frame id out of range");
    fid = static_cast<pinocchio::FrameIndex>(opt.frame);
    if (program.size() > 0) {
      con = parse_program(program);
      m = con->m;
      stationary = con->stationary;
    } else {
      m = m_python;
      stationary = stationary_python;
    }
    if (m != opt.m) throw std::invalid_argument("the constraint's m does not match");
    if (m < 1 || m >= nv) throw std::invalid_argument("need 1 <= m < nv");
    k = opt.k;
    if (k != static_cast<int>(opt.rows.size()) || k < 1 || k > 6)
      throw std::invalid_argument("bad workspace rows");
    l = nv - m;
    if (opt.kp.size() != l || opt.kd.size() != l || opt.ki.size() != l)
      throw std::invalid_argument("motion gains must have l entries");
    if (opt.kf.size() != k || opt.kfi.size() != k)
      throw std::invalid_argument("force gains must have k entries");
    if (opt.limits.size() != 0 && opt.limits.size() != nv)
      throw std::invalid_argument("limits must have nv entries");
    if (opt.frozen && program.size() == 0)
      throw std::invalid_argument("frozen needs a compiled constraint program");
    has_ki = opt.ki.cwiseAbs().maxCoeff() > 0.0;
    has_kfi = opt.kfi.cwiseAbs().maxCoeff() > 0.0;
    clamp_w = has_kfi && std::isfinite(opt.kfi_limit);
    w_lim.resize(k);
    for (int i = 0; i < k; ++i)
      w_lim[i] = opt.kfi[i] > 0 ? opt.kfi_limit / opt.kfi[i]
                                : std::numeric_limits<double>::infinity();
    all_rows = (k == 6);
    for (int i = 0; i < 6; ++i) {
      bool in = false;
      for (int r : opt.rows) in = in || (r == i);
      if (!in) off_rows.push_back(i);
    }
    for (int i = 0; i < k; ++i) {
      if (opt.rows[i] < 3) { lin.push_back(i); axes_lin.push_back(opt.rows[i]); }
      else { ang.push_back(i); axes_ang.push_back(opt.rows[i] - 3); }
    }
    moment = opt.fric == 2 && opt.r_local.norm() > 0.0 && !ang.empty();
    // work arrays
    J6.setZero(6, nv);
    zeros = VectorXd::Zero(nv);
    err.resize(nv); errd.resize(nv);
    R_work.resize(m, nv); A2.resize(m, m); A2inv.resize(m, m); best_inv.resize(m, m);
    fz_h.resize(m); fz_ht.resize(m); fz_cneg.resize(m); fz_c0.resize(m); fz_gamma.resize(m);
    fz_G.resize(m, 6);
    norms.resize(nv);
    GG.resize(m, m); Dinv_rhs.resize(nv, m + k); X2.resize(m, m + k);
    S.resize(k, k); Xk.resize(k, k); F3.resize(3, k);
    tmp_nv.resize(nv); tmp_k.resize(k); tmp_k2.resize(k); tmp_l.resize(l);
    JS.resize(nv, k);
    llt = Eigen::LLT<MatrixXd>(nv);
    lu = Eigen::PartialPivLU<MatrixXd>(m);
    dep.assign(m, -1);
    ind.assign(l, -1);
    build_layout();
  }

  ~Kernel()
  {
    if (attached) PyBuffer_Release(&view);
  }

  int size() const { return total; }

  // the sections of the buffer: [(name, offset, rows, cols), ...] (row-major matrices)
  bp::list layout() const
  {
    bp::list out;
    for (const auto & s : sections) out.append(bp::make_tuple(s.name, s.off, s.rows, s.cols));
    return out;
  }

  void attach(bp::object array)
  {
    if (attached) throw std::invalid_argument("a buffer is already attached");
    B = attach_buffer(array.ptr(), view, total);
    attached = true;
    owner = array;
  }

  // terms: None (a compiled constraint), the Python constraint's terms (a callable), or the
  // dict of fd.hpp (a FunctionConstraint, or a Moving on a FunctionMotion around the
  // compiled constraint): user functions the kernel differentiates itself
  void set_callbacks(bp::object terms, bp::object force)
  {
    if (PyDict_Check(terms.ptr())) {
      fd::attach(bp::dict(terms), m, con, stationary, fd_terms, fd_motion);
      terms = bp::object();
    }
    terms_cb = terms;
    force_cb = force;
  }

  // FORCE_FUNCTION: fn(placement, t) is the user's function; a float64 vector (k,) it
  // returns is read here, anything else goes to check(value, t), which validates it and
  // writes w_raw (or raises: the step declines and the Python law reports it)
  void set_force_function(bp::object fn, bp::object check)
  {
    force_fn = fn;
    force_cb = check;
  }

  // One step at (t, q, v) with the measured (already filtered) wrench w and the motion
  // sample (qD, vD, aD). mode 0: compute() (the integrals advance from the state section,
  // which is committed on success); mode 1: evaluate() (the integrals Z_in, W_in, nothing
  // committed).
  // The binding's entry: Python objects in, read through the buffer protocol (no copy, no
  // conversion); anything but a float t and contiguous float64 vectors of the right
  // lengths declines (BAD_INPUT), and the Python law reports what is wrong.
  int step_py(bp::object t, bp::object q, bp::object v, bp::object w, bp::object qD,
              bp::object vD, bp::object aD, int mode)
  {
    if (!attached) throw std::invalid_argument("attach a buffer first");
    if (!PyFloat_CheckExact(t.ptr())) return BAD_INPUT;
    Input iq(q.ptr(), nq), iv(v.ptr(), nv), iw(w.ptr(), k), iqD(qD.ptr(), nq), ivD(vD.ptr(), nv),
      iaD(aD.ptr(), nv);
    if (!(iq.ok && iv.ok && iw.ok && iqD.ok && ivD.ok && iaD.ok)) return BAD_INPUT;
    return step(PyFloat_AS_DOUBLE(t.ptr()), iq.map(), iv.map(), iw.map(), iqD.map(), ivD.map(),
                iaD.map(), mode);
  }

  typedef Eigen::Map<const VectorXd> CMap;

  int step(double t, const CMap & q, const CMap & v, const CMap & w, const CMap & qD,
           const CMap & vD, const CMap & aD, int mode)
  {
    if (!std::isfinite(t) || !q.allFinite() || !v.allFinite() || !w.allFinite() ||
        !qD.allFinite() || !vD.allFinite() || !aD.allFinite())
      return NON_FINITE;
    const bool compute = (mode == 0);
    vec(S_q_in) = q;
    vec(S_v_in) = v;
    // ---- the integrals (forward Euler with the previous call's rates; compute() only)
    VMap Zu = vec(S_Z_used), Wu = vec(S_W_used);
    double dt = 0.0;
    if (compute) {
      Zu = vec(S_Z);
      Wu = vec(S_W);
      if (B[off(S_has_last)] != 0.0) {
        dt = t - B[off(S_t_prev)];
        if (dt < 0.0) return TIME_BACK;
        if (B[off(S_sat_prev)] == 0.0) {
          Zu += dt * vec(S_rate);
          Wu += dt * vec(S_ferr);
          if (clamp_w) Wu = Wu.cwiseMax(-w_lim).cwiseMin(w_lim);
        }
        if (!Zu.allFinite() || !Wu.allFinite()) return OVERFLOW_;
      }
    } else {
      Zu = vec(S_Z_in);
      Wu = vec(S_W_in);
    }
    // ---- the Pinocchio terms, once
    using namespace pinocchio;
    pinocchio_terms(model, data, fid, q, v, zeros, J6, drift6, nu);
    const pinocchio::SE3 & oMf = data.oMf[fid];
    // ---- the constraint terms
    RMap Rb = mat(S_R);
    Rb = oMf.rotation();
    vec(S_p) = oMf.translation();
    vec(S_nu) = nu;
    VMap h = vec(S_h), h_t = vec(S_h_t), c = vec(S_drift);
    RMap G = mat(S_G);
    if (con) {
      Eigen::Map<GMat> Gm(G.data(), m, 6);
      if (!con->terms(oMf.rotation(), oMf.translation(), t, nu, h, Gm, h_t, c) ||
          (fd_motion && fd_motion->failed))
        return CONSTRAINT;
    } else if (fd_terms) {  // the user's h, differentiated here (fd.hpp)
      try {
        placement_obj = bp::object(pinocchio::SE3(oMf));  // a pin.SE3 (a copy)
      } catch (const bp::error_already_set &) {
        PyErr_Clear();
        return CONSTRAINT;
      }
      if (!fd_terms->terms(oMf, placement_obj, t, nu, h.data(), G.data(), h_t.data(), c.data()))
        return CONSTRAINT;
    } else {
      try {
        placement_obj = bp::object(pinocchio::SE3(oMf));  // a pin.SE3 (a copy)
        terms_cb(t, placement_obj, Vec6(nu));
      } catch (const bp::error_already_set &) {
        PyErr_Clear();
        return CONSTRAINT;
      }
    }
    VMap gamma = vec(S_gamma);
    gamma.noalias() = G * drift6;
    gamma += c;
    if (!h.allFinite() || !G.allFinite() || !h_t.allFinite() || !gamma.allFinite())
      return NON_FINITE;
    if (opt.frozen) {
      // surface_motion_terms=False (ConstraintManifold.frozen_gamma): the drift c(nu, t) is
      // a quadratic form in (nu, 1); its curvature part (c(nu) + c(-nu)) / 2 - c(0) is what
      // a controller designed for a stationary surface uses
      Eigen::Map<GMat> Gz(fz_G.data(), m, 6);
      if (!con->terms(oMf.rotation(), oMf.translation(), t, -nu, fz_h, Gz, fz_ht, fz_cneg) ||
          !con->terms(oMf.rotation(), oMf.translation(), t, Vec6::Zero(), fz_h, Gz, fz_ht,
                      fz_c0) ||
          (fd_motion && fd_motion->failed))
        return CONSTRAINT;
      fz_gamma.noalias() = G * drift6;
      fz_gamma += 0.5 * (c + fz_cneg) - fz_c0;
      if (!fz_gamma.allFinite()) return NON_FINITE;
    }
    const double gmax = G.cwiseAbs().maxCoeff();
    for (int i : off_rows)
      if (G.col(i).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + gmax)) return WORKSPACE;
    RMap A = mat(S_A);
    A.noalias() = G * J6;
    RMap G_w = mat(S_G_w), J_E = mat(S_J_E);
    for (int j = 0; j < k; ++j) {
      G_w.col(j) = G.col(opt.rows[j]);
      J_E.row(j) = J6.row(opt.rows[j]);
    }
    // ---- the partition (ConstraintManifold.evaluate's rule)
    const double scale = std::sqrt(G.squaredNorm() * J6.squaredNorm());
    const double normA = A.norm();
    VMap depb = vec(S_dep);
    bool have = depb[0] >= 0.0;
    std::vector<int> part(m), best(m);
    if (have) {
      for (int i = 0; i < m; ++i) part[i] = static_cast<int>(depb[i]);
    } else if (!choose(A, scale, part)) {
      return PARTITION;
    }
    double cond = invert(A, part, normA, A2inv);
    bool repart = false;  // ManifoldState.repartitioned: the hysteresis rule switched
    if (cond > opt.rep_thr && opt.auto_rep) {
      if (!choose(A, scale, best)) return PARTITION;
      if (best != part) {
        const double cb = invert(A, best, normA, best_inv);
        if (cb < 0.5 * cond) {
          part = best;
          A2inv = best_inv;
          cond = cb;
          repart = true;
        }
      }
    }
    double singular = std::numeric_limits<double>::infinity();
    if (std::isfinite(cond)) singular = scale * (m == 1 ? std::abs(A2inv(0, 0)) : A2inv.norm());
    if (!(singular <= opt.sing_thr)) return PARTITION;
    set_indices(part);
    // ---- J_g, gbar, the acceleration drift (eqns 3.5, 3.7'')
    RMap grad_g = mat(S_grad_g), J_g = mat(S_J_g);
    VMap gbar = vec(S_gbar), accel = vec(S_accel);
    for (int j = 0; j < l; ++j) grad_g.col(j).noalias() = -A2inv * A.col(ind[j]);
    J_g.setZero();
    for (int j = 0; j < l; ++j) J_g(ind[j], j) = 1.0;
    for (int i = 0; i < m; ++i) J_g.row(dep[i]) = grad_g.row(i);
    gbar.setZero();
    accel.setZero();
    for (int i = 0; i < m; ++i) {
      if (!stationary) gbar[dep[i]] = -A2inv.row(i).dot(h_t);
      accel[dep[i]] = -A2inv.row(i).dot(gamma);
    }
    // ---- Pi_f = G_w' (G_w G_w')^-1 G_w (eqn 3.9)
    RMap Pi_f = mat(S_Pi_f);
    if (m == 1) {
      const double gg = G_w.row(0).squaredNorm();
      Pi_f.noalias() = G_w.row(0).transpose() * (G_w.row(0) * (1.0 / gg));
    } else {
      GG.noalias() = G_w * G_w.transpose();
      Pi_f.noalias() = G_w.transpose() * GG.partialPivLu().solve(MatrixXd(G_w));
    }
    // ---- the motion law (eqn 4.17)
    difference(model, q, qD, err);
    errd = vD - v;
    VMap e = vec(S_e), ed = vec(S_e_dot), z = vec(S_z), u = vec(S_u);
    for (int j = 0; j < l; ++j) {
      e[j] = err[ind[j]];
      ed[j] = errd[ind[j]];
      z[j] = Zu[ind[j]];
      u[j] = aD[ind[j]] + opt.kp[j] * e[j] + opt.kd[j] * ed[j];
      if (has_ki) u[j] += opt.ki[j] * z[j];
    }
    VMap qdd = vec(S_qdd);
    qdd.noalias() = J_g * u;
    if (opt.frozen) {  // the law's drift is the frozen surface's (the record keeps accel)
      for (int i = 0; i < m; ++i) qdd[dep[i]] -= A2inv.row(i).dot(fz_gamma);
    } else {
      qdd += accel;
    }
    // ---- the desired wrench
    VMap w_raw = vec(S_w_raw), w_des = vec(S_w_des);
    if (opt.force == ZERO_FORCE) {
      w_raw.setZero();
    } else if (opt.force == CONSTRAINT_FORCE) {
      const double s = ramp_scale(t);
      if (m == 1) {
        const double gn = G_w.row(0).norm();
        w_raw = G_w.row(0).transpose() * (-(opt.magnitudes[0] * s) / gn);
      } else {
        w_raw.setZero();
        for (int i = 0; i < m; ++i) {
          const double f = opt.magnitudes.size() == m ? opt.magnitudes[i] : opt.magnitudes[0];
          w_raw -= G_w.row(i).transpose() * (f * s / G_w.row(i).norm());
        }
      }
    } else if (opt.force == FORCE_CALLBACK) {
      try {
        if (con) placement_obj = bp::object(pinocchio::SE3(oMf));
        force_cb(t, placement_obj);
      } catch (const bp::error_already_set &) {
        PyErr_Clear();
        return CONSTRAINT;
      }
      if (!w_raw.allFinite()) return NON_FINITE;
    } else {  // FORCE_FUNCTION
      try {
        if (con) placement_obj = bp::object(pinocchio::SE3(oMf));
        bp::object value = force_fn(placement_obj, t);
        bool read = false;
        {
          Input in(value.ptr(), k);
          if (in.ok) {
            w_raw = in.map();
            read = true;
          }
        }
        if (!read) force_cb(value, t);
      } catch (const bp::error_already_set &) {
        PyErr_Clear();
        return CONSTRAINT;
      }
      if (!w_raw.allFinite()) return NON_FINITE;
    }
    w_des.noalias() = Pi_f * w_raw;
    // the test of warn_projection: a desired wrench with a motion-subspace part
    B[off(S_leak)] = (w_raw - w_des).norm() > 1e-6 * std::max(1.0, w_raw.norm()) ? 1.0 : 0.0;
    // ---- the torque (eqn 4.24)
    VMap tau_free = vec(S_tau_free);
    RMap gain = mat(S_gain);
    tau_free.noalias() = data.M * qdd;
    tau_free += data.nle;
    if (opt.kf_scalar) {
      const double kf = opt.kf[0];
      tmp_k = (1.0 + kf) * w_des;
      if (has_kfi) {
        tmp_k2.noalias() = Pi_f * Wu;
        integral_term(tmp_k2);
        tmp_k.noalias() += Pi_f * tmp_k2;
      }
      tau_free.noalias() += J_E.transpose() * tmp_k;
      gain.noalias() = (-kf) * (J_E.transpose() * Pi_f);
    } else {
      tmp_k = (1.0 + opt.kf.array()) * w_des.array();
      if (has_kfi) {
        tmp_k2.noalias() = Pi_f * Wu;
        integral_term(tmp_k2);
        tmp_k += tmp_k2;
      }
      tmp_k2.noalias() = Pi_f * tmp_k;
      tau_free.noalias() += J_E.transpose() * tmp_k2;
      Xk.noalias() = Pi_f * opt.kf.asDiagonal();
      S.noalias() = Xk * Pi_f;
      gain.noalias() = -(J_E.transpose() * S);
    }
    // ---- the measured friction compensation (MeasuredCompensation.terms)
    VMap L = vec(S_L), alpha_b = vec(S_alpha);
    alpha_b[0] = 1.0;
    if (opt.fric != 0) {
      shape_S(Pi_f, oMf.rotation());
      JS.noalias() = J_E.transpose() * S;
      gain += JS;
      if (opt.fric_rate > 0.0) {
        llt.compute(data.M);
        Dinv_rhs.leftCols(m) = A.transpose();
        Dinv_rhs.rightCols(k) = JS;
        llt.solveInPlace(Dinv_rhs);
        X2.noalias() = A * Dinv_rhs;
        RMap Lm(L.data(), m, k);
        if (m == 1) Lm = X2.rightCols(k) / X2(0, 0);
        else Lm = X2.leftCols(m).partialPivLu().solve(MatrixXd(X2.rightCols(k)));
        const bool has_y = B[off(S_has_y)] != 0.0;
        const double a = has_y ? 1.0 - std::exp(-opt.fric_rate * std::max(t - B[off(S_tf)], 0.0)) : 1.0;
        alpha_b[0] = a;
        if (a < 1.0) {
          gain.noalias() -= (1.0 - a) * (A.transpose() * Lm);
          if (has_y) tau_free.noalias() += (1.0 - a) * (A.transpose() * vec(S_y));
        }
      }
    }
    // ---- tau for the measured wrench, the saturation rule (ControlOutput.torque)
    VMap tau = vec(S_tau), tau_motion = vec(S_tau_motion), sat = vec(S_sat);
    tau = tau_free;
    tau.noalias() += gain * w;
    tmp_l = u;
    tmp_nv.noalias() = J_g * tmp_l;
    tau_motion.noalias() = data.M * tmp_nv;
    sat[0] = 1.0; sat[1] = 0.0; sat[2] = 0.0;
    // (evaluate() applies no limits: ControlOutput.torque does, as in the Python law)
    if (compute && opt.limits.size() && (tau.cwiseAbs().array() > opt.limits.array()).any())
      saturate(tau, tau_motion, sat);
    if (!tau.allFinite() || !tau_free.allFinite() || !gain.allFinite()) return NON_FINITE;
    // ---- the rates of the integrals, the outputs of ManifoldState
    VMap rate_out = vec(S_rate_out), ferr_out = vec(S_ferr_out);
    tmp_nv.noalias() = J_g * e;
    rate_out = tmp_nv;
    ferr_out = w_des;
    ferr_out.noalias() -= Pi_f * w;
    B[off(S_cond)] = cond;
    B[off(S_repartitioned)] = repart ? 1.0 : 0.0;
    for (int i = 0; i < m; ++i) depb[i] = dep[i];
    if (compute) {  // commit
      vec(S_Z) = Zu;
      vec(S_W) = Wu;
      B[off(S_t_prev)] = t;
      B[off(S_has_last)] = 1.0;
      B[off(S_sat_prev)] = sat[1];
      vec(S_rate) = rate_out;
      vec(S_ferr) = ferr_out;
      if (opt.fric != 0 && opt.fric_rate > 0.0) {
        RMap Lm(L.data(), m, k);
        VMap y = vec(S_y);
        const bool has_y = B[off(S_has_y)] != 0.0;
        tmp_m.noalias() = Lm * w;
        if (has_y) y += alpha_b[0] * (tmp_m - y);
        else y = tmp_m;
        B[off(S_tf)] = t;
        B[off(S_has_y)] = 1.0;
      }
    }
    return (repart || !have) ? 1 : 0;  // 1: the partition changed
  }

  // the buffer's sections, for C++ users of a kernel (e.g. a simulator stage that reads
  // tau_free and gain after a step in mode 1): valid until the next step
  VMap vec(const char * name)
  {
    const Section & s = sections[index.at(name)];
    return VMap(B + s.off, s.rows * s.cols);
  }
  RMap mat(const char * name)
  {
    const Section & s = sections[index.at(name)];
    return RMap(B + s.off, s.rows, s.cols);
  }
  int dof() const { return nv; }
  int workspace_dim() const { return k; }
  int dim() const { return m; }

private:

  pinocchio::Model model;
  pinocchio::Data data;
  Options opt;
  pinocchio::FrameIndex fid;
  std::unique_ptr<Constraint> con;
  std::unique_ptr<fd::FunctionTerms> fd_terms;  // a FunctionConstraint (fd.hpp)
  const fd::FunctionMotion * fd_motion = nullptr;  // the motion of con, a FunctionMotion
  bp::object terms_cb, force_cb, force_fn, owner, placement_obj;
  int nq, nv, m, k, l;
  bool stationary, has_ki, has_kfi, clamp_w, all_rows, moment;
  VectorXd w_lim;
  std::vector<int> off_rows, lin, ang, axes_lin, axes_ang, dep, ind;
  std::vector<Section> sections;
  std::map<std::string, int> index;
  int total = 0;
  Py_buffer view;
  bool attached = false;
  double * B = nullptr;
  // work arrays
  MatrixXd J6, R_work, A2, A2inv, best_inv, GG, Dinv_rhs, X2, S, Xk, F3, JS;
  // the frozen-surface drift (opt.frozen): the terms at -nu and at 0, and its gamma
  VectorXd fz_h, fz_ht, fz_cneg, fz_c0, fz_gamma;
  GMat fz_G;
  VectorXd zeros, err, errd, norms, tmp_nv, tmp_k, tmp_k2, tmp_l, tmp_m;
  Vec6 drift6, nu;
  Eigen::LLT<MatrixXd> llt;
  Eigen::PartialPivLU<MatrixXd> lu;

  void add(Sec id, const std::string & name, int rows, int cols)
  {
    if (id != static_cast<int>(sections.size())) throw std::logic_error("layout order");
    index[name] = static_cast<int>(sections.size());
    sections.push_back(Section{name, total, rows, cols});
    total += rows * cols;
  }

  void build_layout()
  {
    // the callbacks' inputs and outputs (and the compiled constraint's terms)
    add(S_R, "R", 3, 3); add(S_p, "p", 3, 1); add(S_nu, "nu", 6, 1);
    add(S_h, "h", m, 1); add(S_G, "G", m, 6); add(S_h_t, "h_t", m, 1); add(S_drift, "drift", m, 1);
    add(S_G_w, "G_w", m, k); add(S_w_raw, "w_raw", k, 1);
    add(S_Z_in, "Z_in", nv, 1); add(S_W_in, "W_in", k, 1); add(S_q_in, "q_in", nq, 1); add(S_v_in, "v_in", nv, 1);
    // the controller's state
    add(S_t_prev, "t_prev", 1, 1); add(S_has_last, "has_last", 1, 1); add(S_sat_prev, "sat_prev", 1, 1);
    add(S_Z, "Z", nv, 1); add(S_W, "W", k, 1); add(S_rate, "rate", nv, 1); add(S_ferr, "ferr", k, 1);
    add(S_tf, "tf", 1, 1); add(S_has_y, "has_y", 1, 1); add(S_y, "y", m, 1); add(S_dep, "dep", m, 1);
    // the outputs
    add(S_tau, "tau", nv, 1); add(S_tau_free, "tau_free", nv, 1); add(S_gain, "gain", nv, k);
    add(S_e, "e", l, 1); add(S_e_dot, "e_dot", l, 1); add(S_z, "z", l, 1); add(S_u, "u", l, 1);
    add(S_qdd, "qdd", nv, 1); add(S_w_des, "w_des", k, 1); add(S_rate_out, "rate_out", nv, 1); add(S_ferr_out, "ferr_out", k, 1);
    add(S_tau_motion, "tau_motion", nv, 1); add(S_sat, "sat", 3, 1);
    add(S_A, "A", m, nv); add(S_gamma, "gamma", m, 1); add(S_grad_g, "grad_g", m, l); add(S_J_g, "J_g", nv, l);
    add(S_gbar, "gbar", nv, 1); add(S_accel, "accel", nv, 1); add(S_J_E, "J_E", k, nv); add(S_Pi_f, "Pi_f", k, k);
    add(S_cond, "cond", 1, 1); add(S_repartitioned, "repartitioned", 1, 1); add(S_L, "L", m, k); add(S_alpha, "alpha", 1, 1);
    add(S_Z_used, "Z_used", nv, 1); add(S_W_used, "W_used", k, 1); add(S_leak, "leak", 1, 1);
    tmp_m.resize(m);
  }

  int off(Sec id) const { return sections[id].off; }

public:
  // a section by its id (no lookup: the step's own accessors)
  VMap vec(Sec id)
  {
    const Section & x = sections[id];
    return VMap(B + x.off, x.rows * x.cols);
  }
  RMap mat(Sec id)
  {
    const Section & x = sections[id];
    return RMap(B + x.off, x.rows, x.cols);
  }

private:

  double ramp_scale(double t) const
  {
    if (opt.ramp <= 0.0 || t >= opt.ramp) return 1.0;
    if (t <= 0.0) return 0.0;
    const double s = t / opt.ramp;
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
  }

  // the integral term K_FI W, clipped (the anti-windup clamp), in place
  void integral_term(VectorXd & x) const
  {
    x = opt.kfi.cwiseProduct(x);
    if (clamp_w) x = x.cwiseMax(-opt.kfi_limit).cwiseMin(opt.kfi_limit);
  }

  // choose_partition: column-pivoted QR (Businger-Golub) on A
  bool choose(const RMap & A, double scale, std::vector<int> & out)
  {
    R_work = A;
    std::vector<int> chosen;
    scale = std::max(scale, std::numeric_limits<double>::min());
    for (int s = 0; s < m; ++s) {
      norms = R_work.colwise().squaredNorm().transpose();
      for (int j : chosen) norms[j] = -1.0;
      Eigen::Index j;
      norms.maxCoeff(&j);
      if (norms[j] <= (1e-12 * scale) * (1e-12 * scale)) return false;
      const VectorXd uvec = R_work.col(j) / std::sqrt(norms[j]);
      R_work -= uvec * (uvec.transpose() * R_work);
      chosen.push_back(static_cast<int>(j));
    }
    std::sort(chosen.begin(), chosen.end());
    out = chosen;
    return true;
  }

  // A2^-1 of the partition's dependent columns and the conditioning |A| |A2^-1|
  double invert(const RMap & A, const std::vector<int> & d, double normA, MatrixXd & inv)
  {
    const double inf = std::numeric_limits<double>::infinity();
    if (m == 1) {
      const double a = A(0, d[0]);
      if (a == 0.0) { inv.setConstant(inf); return inf; }
      inv(0, 0) = 1.0 / a;
      return normA / std::abs(a);
    }
    for (int i = 0; i < m; ++i) A2.col(i) = A.col(d[i]);
    lu.compute(A2);
    if ((lu.matrixLU().diagonal().array() == 0.0).any()) { inv.setConstant(inf); return inf; }
    inv = lu.inverse();
    if (!inv.allFinite()) { inv.setConstant(inf); return inf; }
    return normA * inv.norm();
  }

  void set_indices(const std::vector<int> & part)
  {
    dep = part;
    int n = 0, r = 0;
    for (int j = 0; j < nv; ++j) {
      if (r < m && dep[r] == j) { ++r; continue; }
      ind[n++] = j;
    }
  }

  // S (k x k) with omega_f = S omega_c: Pi_m, or Pi_m [f_m; r x f_m] (MeasuredCompensation.shape)
  void shape_S(const RMap & Pi_f, const Eigen::Matrix3d & R)
  {
    MatrixXd P = MatrixXd::Identity(k, k) - MatrixXd(Pi_f);
    if (opt.fric == 1) { S = P; return; }
    Xk.setZero();
    for (int i : lin) Xk.row(i) = P.row(i);
    if (moment) {
      F3.setZero();
      for (size_t a = 0; a < lin.size(); ++a) F3.row(axes_lin[a]) = P.row(lin[a]);
      const Eigen::Vector3d r = R * opt.r_local;
      Eigen::Matrix3d sk;
      sk << 0.0, -r[2], r[1], r[2], 0.0, -r[0], -r[1], r[0], 0.0;
      for (size_t a = 0; a < ang.size(); ++a) Xk.row(ang[a]) = sk.row(axes_ang[a]) * F3;
    }
    S.noalias() = P * Xk;
  }

  // motion_scale and the clip of ControlOutput.torque
  void saturate(VMap & tau, const VMap & b, VMap & sat)
  {
    const VectorXd & L = opt.limits;
    const double inf = std::numeric_limits<double>::infinity();
    double s = inf;
    bool any_fit = false, all_fit = true;
    for (int i = 0; i < nv; ++i) {
      const double a = tau[i] - b[i];
      const bool fits = std::abs(a) <= L[i];
      all_fit = all_fit && fits;
      if (!fits) continue;
      any_fit = true;
      double hi = inf;
      if (b[i] > 0) hi = (L[i] - a) / b[i];
      else if (b[i] < 0) hi = (-L[i] - a) / b[i];
      s = std::min(s, hi);
    }
    s = any_fit ? std::min(1.0, std::max(0.0, s)) : 0.0;
    for (int i = 0; i < nv; ++i) {
      double x = tau[i] - b[i] + s * b[i];
      if (!all_fit) x = std::min(std::max(x, -L[i]), L[i]);
      tau[i] = x;
    }
    sat[0] = s;
    sat[1] = 1.0;
    sat[2] = all_fit ? 0.0 : 1.0;
  }
};

} // namespace mf
