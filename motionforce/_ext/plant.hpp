// motionforce._cstep: the plant's contact dynamics and one Simulator RK4 step, compiled
// (issue 11).
//
// Plant computes what motionforce.plants.contact_dynamics.ContactDynamics (the reference
// implementation; its module docstring derives the law) computes at one (t, q, v): the
// Pinocchio terms of the plant's own model (which may differ from the controller's, e.g.
// scaled inertias), the terms of the plant's surface (a compiled constraint of
// constraints.hpp, which may differ from the controller's; no surface: m = 0), rigid rows
// with Baumgarte stabilisation, compliant Kelvin-Voigt surface rows, regularised Coulomb
// plus viscous friction (relative to the outermost Moving surface), and the exact solve of
// the dynamics with the force loop closed through a controller torque affine in the wrench,
// tau = tau_free + B omega_c, followed by the plant's effort-limit clip. It also computes the
// contact figures of ContactDynamics.summary, the test of ContactDynamics.check (as a flag)
// and the rows in contact of ContactDynamics.row_contact.
//
// Stage runs one step of Simulator._run_continuous: the four RK4 stages (the controller's
// Kernel in mode 1, then the plant) and the update (pinocchio::integrate for q), with the
// motion reference sampled by the caller at t, t + dt/2 and t + dt; it works in one float64
// numpy buffer (the state, the samples and the first stage's record; layout() names them). A code < 0 (the kernel
// declines, the dynamics are singular or not finite) or 2 (the contact check fails at the
// first stage) leaves the state untouched: the caller runs the Python path for that step,
// which raises or warns with the package's message.
#pragma once

#include "kernel.hpp"

namespace mf
{

enum PlantCode
{
  PLANT_UNDEFINED = -20, // the surface is undefined here or a term is not finite
  PLANT_SINGULAR = -21,  // the constrained dynamics are singular
  PLANT_NON_FINITE = -22,
  CHECK_FAILED = 2,      // the rigid contact check failed at the first stage
};

// the plant's options (written by ContactDynamics.kernel_options())
struct PlantOptions
{
  int frame;
  std::vector<int> rows;        // workspace rows among the 6 twist axes (k)
  double baumgarte;             // 1/s
  bool compliant;
  double stiffness, damping;    // N/m, N s/m
  std::vector<int> unilateral;  // (m) 1: a surface row
  bool friction;
  double mu, viscous, slip;     // -, N s/m, m/s
  VectorXd effort;              // (nv) effort limits (inf: none)
  bool clip;                    // clip the applied torque to the effort limits
  double pull_tol, res_lim;     // N, units of h
};

class Plant
{
public:
  Plant(const pinocchio::Model & model_, const PlantOptions & o, const VectorXd & program)
  : model(model_), data(model_), opt(o)
  {
    nq = model.nq;
    nv = model.nv;
    if (opt.frame < 0 || opt.frame >= static_cast<int>(model.nframes))
      throw std::invalid_argument("frame id out of range");
    fid = static_cast<pinocchio::FrameIndex>(opt.frame);
    k = static_cast<int>(opt.rows.size());
    if (k < 1 || k > 6) throw std::invalid_argument("bad workspace rows");
    m = 0;
    if (program.size() > 0) {
      con = parse_program(program);
      m = con->m;
      moving = dynamic_cast<const Moving *>(con.get());
    }
    if (static_cast<int>(opt.unilateral.size()) != m)
      throw std::invalid_argument("unilateral must have m entries");
    if (opt.effort.size() != nv) throw std::invalid_argument("effort must have nv entries");
    uni.resize(m);
    has_uni = false;
    all_uni = true;
    for (int i = 0; i < m; ++i) {
      uni[i] = opt.unilateral[i] ? 1.0 : 0.0;
      has_uni = has_uni || opt.unilateral[i];
      all_uni = all_uni && opt.unilateral[i];
    }
    for (int i = 0; i < m; ++i)
      if (!opt.compliant || !opt.unilateral[i]) rigid.push_back(i);
      else soft.push_back(i);
    all_rigid = !opt.compliant || !has_uni;
    plain = all_rigid && !opt.friction;
    for (int j = 0; j < k; ++j)
      if (opt.rows[j] < 3) lin_ws.push_back(j);
    E_w.setZero(k, 3);
    for (int j : lin_ws) E_w(j, opt.rows[j]) = 1.0;
    const int r = static_cast<int>(rigid.size());
    J6.setZero(6, nv);
    zeros = VectorXd::Zero(nv);
    G.resize(m, 6); A.resize(m, nv); G_w.resize(m, k);
    h.resize(m); h_t.resize(m); c.resize(m); gamma.resize(m); hdot.resize(m); rhs.resize(m);
    g.resize(m); inv_g.resize(m); depth.resize(m); lam_known.setZero(m);
    vt.resize(m, 3); F.setZero(3, m); f0.setZero(); tau0.setZero(nv); w0.setZero(k);
    W.resize(k, r); Abar.resize(r, nv); A_R.resize(r, nv); rhs_R.resize(r);
    X.resize(nv, r); S.resize(r, r); lam_R.resize(r);
    qdd.resize(nv); lam.resize(m); wrench.resize(k); tau.resize(nv); u.resize(nv);
    a0.resize(nv); tmp_k.resize(k);
    llt = Eigen::LLT<MatrixXd>(nv);
  }

  int dof() const { return nv; }
  int nq_() const { return nq; }
  int rows() const { return m; }
  int workspace_dim() const { return k; }
  const pinocchio::Model & pin_model() const { return model; }

  // the terms at (t, q, v) (ContactDynamics.terms); false: undefined or not finite
  bool terms(double t, const Eigen::Ref<const VectorXd> & q, const Eigen::Ref<const VectorXd> & v)
  {
    using namespace pinocchio;
    pinocchio_terms(model, data, fid, q, v, zeros, J6, drift6, nu);
    const pinocchio::SE3 & oMf = data.oMf[fid];
    position = oMf.translation();
    llt.compute(data.M);
    if (llt.info() != Eigen::Success) return false;
    has_f0 = false;
    has_known = false;
    if (!m) return data.nle.allFinite();
    if (!con->terms(oMf.rotation(), oMf.translation(), t, nu, h, G, h_t, c)) return false;
    A.noalias() = G * J6;
    gamma.noalias() = G * drift6;
    gamma += c;
    for (int j = 0; j < k; ++j) G_w.col(j) = G.col(opt.rows[j]);
    hdot.noalias() = A * v;
    hdot += h_t;
    const double a = opt.baumgarte;
    rhs = -gamma - 2 * a * hdot - (a * a) * h;
    if (!rhs.allFinite() || !A.allFinite()) return false;
    if (plain) {
      A_R = A;
      rhs_R = rhs;
      W = G_w.transpose();
      Abar = A;
      return true;
    }
    contact_terms(t, v);
    return tau0.allFinite() && w0.allFinite() && Abar.allFinite() && W.allFinite();
  }

  // qdd, lam, wrench, tau for tau = tau_free + B omega_c (B nv x k row-major; null: none),
  // then the effort-limit clip (ContactDynamics.solve and the Simulator's clip); false:
  // singular or not finite
  bool solve(const Eigen::Ref<const VectorXd> & tau_free, const RMat * B)
  {
    if (!solve_once(tau_free, B)) return false;
    if (opt.clip && (tau.cwiseAbs().array() > opt.effort.array()).any()) {
      const VectorXd clipped = tau.cwiseMax(-opt.effort).cwiseMin(opt.effort);
      if (!solve_once(clipped, nullptr)) return false;
    }
    return qdd.allFinite() && wrench.allFinite();
  }

  // ContactDynamics.check's test: true when a rigid row pulls or the residual is too large
  bool check_fails() const
  {
    if (rigid.empty()) return false;
    double worst = 0.0;
    for (int i : rigid) {
      const double press = -lam[i] * G_w.row(i).norm();
      if (opt.unilateral[i] && press < -opt.pull_tol) return true;
      worst = std::max(worst, std::abs(h[i]));
    }
    return worst > opt.res_lim;
  }

  // ContactDynamics.summary: in_contact, penetration, normal_force, friction (k) into out
  void summary(double & in_contact, double & penetration, double & normal, Eigen::Ref<VectorXd> fr) const
  {
    fr.setZero();
    if (!has_uni) {
      in_contact = m ? 1.0 : 0.0;
      penetration = -std::numeric_limits<double>::infinity();
      normal = 0.0;
      return;
    }
    double top = -std::numeric_limits<double>::infinity(), deep = top, sum = 0.0;
    for (int i = 0; i < m; ++i) {
      if (!opt.unilateral[i]) continue;
      double gi2 = 0.0;
      for (int j : lin_ws) gi2 += G_w(i, j) * G_w(i, j);
      const double gi = std::sqrt(gi2);
      const double d = plain ? -h[i] / std::max(gi, 1e-12) : depth[i];
      const double press = -lam[i] * gi;
      top = std::max(top, press);
      deep = std::max(deep, d);
      sum += std::max(press, 0.0);
    }
    in_contact = (all_rigid ? top >= -opt.pull_tol : top > 0.0) ? 1.0 : 0.0;
    penetration = deep;
    normal = sum;
    if (has_f0) {
      Eigen::Vector3d f = f0;
      if (!opt.compliant) f.noalias() += F * lam_R;
      fr.noalias() = -(E_w * f);
    }
  }

  // ContactDynamics.row_contact: per compliant surface row, 1 where its spring presses
  int soft_rows() const { return all_rigid ? 0 : static_cast<int>(soft.size()); }
  void row_contact(Eigen::Ref<VectorXd> out) const
  {
    for (int j = 0; j < soft_rows(); ++j) out[j] = lam_known[soft[j]] < 0.0 ? 1.0 : 0.0;
  }

  const Vec3 & ee_position() const { return position; }

  // PinocchioPlant.integrate: n RK4 steps of h seconds from (t, q, v) with the torque tau
  // held (already clipped); q, v updated in place on success (0). At each step's first stage
  // the rows in contact (row_contact) are compared with `rows` (have_rows: a previous set
  // exists) and, with `check`, the test of ContactDynamics.check runs: a lift-off (3) or a
  // failed check (CHECK_FAILED) declines, as does a singular or non-finite state (< 0),
  // with nothing changed; on success `rows` holds the last step's first-stage rows.
  int hold(double t, double h, int n, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> v,
           const Eigen::Ref<const VectorXd> & tau_in, Eigen::Ref<VectorXd> rows, bool have_rows,
           bool check)
  {
    const int ns = soft_rows();
    if (q.size() != nq || v.size() != nv || tau_in.size() != nv || rows.size() != ns)
      throw std::invalid_argument("wrong input sizes");
    const VectorXd tq = tau_in;
    VectorXd qc = q, vc = v, q2(nq), v2(nv), v3(nv), v4(nv), a1, a2, a3, dq(nv);
    VectorXd prev = rows, now(ns);
    bool have = have_rows;
    for (int i = 0; i < n; ++i) {
      if (!terms(t, qc, vc) || !solve_once(tq, nullptr)) return PLANT_SINGULAR;
      row_contact(now);
      if (have && ns)
        for (int j = 0; j < ns; ++j)
          if (prev[j] > 0.5 && now[j] < 0.5) return 3;
      prev = now;
      have = true;
      if (check && m && check_fails()) return CHECK_FAILED;
      a1 = qdd;
      dq = 0.5 * h * vc;
      pinocchio::integrate(model, qc, dq, q2);
      v2 = vc + 0.5 * h * a1;
      if (!terms(t + 0.5 * h, q2, v2) || !solve_once(tq, nullptr)) return PLANT_SINGULAR;
      a2 = qdd;
      dq = 0.5 * h * v2;
      pinocchio::integrate(model, qc, dq, q2);
      v3 = vc + 0.5 * h * a2;
      if (!terms(t + 0.5 * h, q2, v3) || !solve_once(tq, nullptr)) return PLANT_SINGULAR;
      a3 = qdd;
      dq = h * v3;
      pinocchio::integrate(model, qc, dq, q2);
      v4 = vc + h * a3;
      if (!terms(t + h, q2, v4) || !solve_once(tq, nullptr)) return PLANT_SINGULAR;
      dq = h / 6.0 * (vc + 2 * v2 + 2 * v3 + v4);
      pinocchio::integrate(model, qc, dq, q2);
      qc = q2;
      vc = vc + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + qdd);
      t = t + h;
    }
    if (!qc.allFinite() || !vc.allFinite()) return PLANT_NON_FINITE;
    q = qc;
    v = vc;
    rows = prev;
    return 0;
  }

  // the outputs of the last solve and terms
  VectorXd qdd, lam, wrench, tau, h, hdot;

private:
  pinocchio::Model model;
  pinocchio::Data data;
  PlantOptions opt;
  pinocchio::FrameIndex fid;
  std::unique_ptr<Constraint> con;
  const Moving * moving = nullptr;
  int nq, nv, m, k;
  bool has_uni, all_uni, all_rigid, plain, has_f0 = false, has_known = false;
  VectorXd uni;
  std::vector<int> rigid, soft, lin_ws;
  GMat G;  // m x 6 row-major (the layout constraints.hpp writes)
  MatrixXd J6, A, G_w, E_w, vt, F, W, Abar, A_R, X, S;
  VectorXd zeros, h_t, c, gamma, rhs, g, inv_g, depth, lam_known, tau0, w0, rhs_R, lam_R, u,
    a0, tmp_k;
  Eigen::Vector3d f0;
  Vec6 drift6, nu;
  Vec3 position;
  Eigen::LLT<MatrixXd> llt;
  Eigen::PartialPivLU<MatrixXd> lu;

  // ContactDynamics._contact_terms: compliant rows and/or friction
  void contact_terms(double t, const Eigen::Ref<const VectorXd> &)
  {
    for (int i = 0; i < m; ++i) {
      g[i] = G.row(i).head<3>().norm();
      inv_g[i] = 1.0 / std::max(g[i], 1e-12);
      depth[i] = -h[i] * inv_g[i];
    }
    if (opt.friction) {
      Vec3 v_rel = nu.head<3>();
      if (moving) {
        MotionState s;
        moving->motion->state(t, s);
        const Vec3 vs = s.vel.head<3>(), ws = s.vel.tail<3>();
        v_rel = v_rel - vs - ws.cross(Vec3(position - s.p));
      }
      for (int i = 0; i < m; ++i) {
        const Vec3 n = G.row(i).head<3>().transpose() * inv_g[i];
        vt.row(i) = (v_rel - n * n.dot(v_rel)).transpose();
      }
    }
    const double vs2 = opt.slip * opt.slip;
    auto J_lin = J6.topRows<3>();
    if (!opt.compliant) {
      // rigid with friction: F[:, j] = mu g_j s_j (surface rows), f0 = -b sum_j v_t,j
      f0.setZero();
      for (int i = 0; i < m; ++i) {
        const double inv_nrm = 1.0 / std::sqrt(vt.row(i).squaredNorm() + vs2);
        F.col(i) = vt.row(i).transpose() * (opt.mu * uni[i] * g[i] * inv_nrm);
        f0 -= opt.viscous * uni[i] * vt.row(i).transpose();
      }
      W = G_w.transpose();
      W.noalias() -= E_w * F;
      Abar = A;
      Abar.noalias() -= F.transpose() * J_lin;
      A_R = A;
      rhs_R = rhs;
      tau0.noalias() = J_lin.transpose() * f0;
      w0.noalias() = -(E_w * f0);
      has_f0 = true;
      return;
    }
    // Kelvin-Voigt surface rows: F_i = max(0, k d_i + c d_i') in contact (d_i > 0)
    f0.setZero();
    for (int i = 0; i < m; ++i) {
      const double kv = opt.stiffness * depth[i] - opt.damping * hdot[i] * inv_g[i];
      const double force = uni[i] * (depth[i] > 0.0 ? std::max(0.0, kv) : 0.0);
      lam_known[i] = -force * inv_g[i];
      if (opt.friction) {
        const double inv_nrm = 1.0 / std::sqrt(vt.row(i).squaredNorm() + vs2);
        f0 -= (opt.mu * force * inv_nrm) * vt.row(i).transpose();
        if (force > 0.0) f0 -= opt.viscous * vt.row(i).transpose();
      }
    }
    has_known = true;
    has_f0 = true;
    tau0.noalias() = J_lin.transpose() * f0;
    tau0.noalias() -= A.transpose() * lam_known;
    w0.noalias() = G_w.transpose() * lam_known;
    w0.noalias() -= E_w * f0;
    for (size_t j = 0; j < rigid.size(); ++j) {
      A_R.row(j) = A.row(rigid[j]);
      rhs_R[j] = rhs[rigid[j]];
      W.col(j) = G_w.row(rigid[j]).transpose();
    }
    Abar = A_R;
  }

  bool solve_once(const Eigen::Ref<const VectorXd> & tau_free, const RMat * B)
  {
    const bool known = m > 0 && !plain;  // tau0 and w0 are defined
    u = tau_free - data.nle;
    if (known) {
      u += tau0;
      if (B) u.noalias() += (*B) * w0;
    }
    a0 = llt.solve(u);
    const int r = static_cast<int>(rigid.size());
    if (!r) {
      if (known) wrench = w0;
      else wrench.setZero();
      tau = tau_free;
      if (B) tau.noalias() += (*B) * wrench;
      if (has_known) lam = lam_known;
      else lam.setZero();
      qdd = a0;
      return true;
    }
    // C = D^-1 (B W - Abar'), S = A_R C
    X = -Abar.transpose();
    if (B) X.noalias() += (*B) * W;
    llt.solveInPlace(X);
    S.noalias() = A_R * X;
    lam_R = rhs_R;
    lam_R.noalias() -= A_R * a0;
    if (r == 1) {
      const double s00 = S(0, 0);
      if (!(std::abs(s00) > 1e-300)) return false;
      lam_R[0] /= s00;
    } else {
      lu.compute(S);
      if ((lu.matrixLU().diagonal().array() == 0.0).any()) return false;
      lam_R = lu.solve(lam_R).eval();
    }
    qdd = a0;
    qdd.noalias() += X * lam_R;
    wrench.noalias() = W * lam_R;
    if (known) wrench += w0;
    if (has_known) lam = lam_known;
    else lam.setZero();
    for (int j = 0; j < r; ++j) lam[rigid[j]] = lam_R[j];
    tau = tau_free;
    if (B) tau.noalias() += (*B) * wrench;
    return lam_R.allFinite();
  }
};

// One RK4 step of the continuous Simulator: the controller's kernel (mode 1) and the plant
// at each stage. The record section (layout()) holds the first stage's figures for the log.
class Stage
{
  struct Section
  {
    std::string name;
    int off, size;
  };

public:
  Stage(Kernel & kernel_, Plant & plant_, bool check_)
  : kernel(kernel_), plant(plant_), check(check_)
  {
    nq = plant.nq_();
    nv = plant.dof();
    k = plant.workspace_dim();
    m = plant.rows();
    if (kernel.dof() != nv || kernel.workspace_dim() != k)
      throw std::invalid_argument("the controller's kernel and the plant differ in nv or k");
    mc = kernel.dim();
    l = nv - mc;
    zero_k = VectorXd::Zero(k);
    for (int s = 0; s < 4; ++s) {
      a[s].resize(nv); zr[s].resize(nv); wr[s].resize(k);
    }
    q2.resize(nq); v2.resize(nv); Z2.resize(nv); W2.resize(k); dq.resize(nv);
    // the state (updated in place by a step) and the motion samples (written by the caller)
    add("q", nq); add("v", nv); add("Z", nv); add("W", k); add("refs", 3 * (nq + 2 * nv));
    add("tau", nv); add("wrench", k); add("lam", m); add("h", m); add("hdot", m);
    add("position", 3); add("w_des", k); add("e", l); add("e_dot", l); add("z", l);
    add("motion_leak", 1); add("dep", mc); add("in_contact", 1); add("penetration", 1);
    add("normal_force", 1); add("friction", k); add("rows_contact", plant.soft_rows());
  }

  ~Stage()
  {
    if (attached) PyBuffer_Release(&view);
    release_log();
  }

  bp::list layout() const
  {
    bp::list out;
    for (const auto & s : sections) out.append(bp::make_tuple(s.name, s.off, s.size));
    return out;
  }
  int size() const { return total; }

  // the buffer (a contiguous float64 numpy array of size()) the step works in: its
  // sections (layout()) hold the state, the motion samples and the first stage's record
  void attach(bp::object array)
  {
    if (attached) throw std::invalid_argument("a buffer is already attached");
    B = attach_buffer(array.ptr(), view, total);
    attached = true;
  }

  // one evaluation of the closed loop (Simulator._rhs) into stage slot s
  int stage(int s, double t, const Eigen::Ref<const VectorXd> & q,
            const Eigen::Ref<const VectorXd> & v, const Eigen::Ref<const VectorXd> & Z,
            const Eigen::Ref<const VectorXd> & W, const Eigen::Ref<const VectorXd> & ref)
  {
    kernel.vec(Kernel::S_Z_in) = Z;
    kernel.vec(Kernel::S_W_in) = W;
    typedef Kernel::CMap CM;
    const int code = kernel.step(t, CM(q.data(), nq), CM(v.data(), nv), CM(zero_k.data(), k),
                                 CM(ref.data(), nq), CM(ref.data() + nq, nv),
                                 CM(ref.data() + nq + nv, nv), 1);
    if (code < 0) return code;
    if (!plant.terms(t, q, v)) return PLANT_UNDEFINED;
    gain = kernel.mat(Kernel::S_gain);
    if (!plant.solve(kernel.vec(Kernel::S_tau_free), &gain)) return PLANT_SINGULAR;
    a[s] = plant.qdd;
    zr[s] = kernel.vec(Kernel::S_rate_out);
    wr[s] = kernel.vec(Kernel::S_w_des);
    wr[s].noalias() -= kernel.mat(Kernel::S_Pi_f) * plant.wrench;
    return 0;
  }

  // one step from (t, q, v, Z, W) (updated in place on success); refs (3, nq + 2 nv): the
  // motion samples [qD, vD, aD] at t, t + dt/2, t + dt; full = false: the first stage only
  // (the record of the last instant)
  // log_row >= 0: the record is also written into row log_row of the bound log (bind_log)
  int rk4(double t, double dt, bool full, int log_row)
  {
    if (!attached) throw std::invalid_argument("attach a buffer first");
    VMap q = sec("q"), v = sec("v"), Z = sec("Z"), W = sec("W");
    const RMap refs(B + sections[index.at("refs")].off, 3, nq + 2 * nv);
    int code = stage(0, t, q, v, Z, W, refs.row(0).transpose());
    if (code < 0) return code;
    if (check && m && plant.check_fails()) return CHECK_FAILED;
    fill_record();
    if (log_row >= 0) write_log(log_row, t, q, v);
    if (!full) return 0;
    const double h2 = 0.5 * dt;
    // stage 2
    dq = h2 * v;
    pinocchio::integrate(plant.pin_model(), q, dq, q2);
    v2 = v + h2 * a[0]; Z2 = Z + h2 * zr[0]; W2 = W + h2 * wr[0];
    if ((code = stage(1, t + h2, q2, v2, Z2, W2, refs.row(1).transpose())) < 0) return code;
    // stage 3 (v2 is stage 2's velocity)
    dq = h2 * v2;
    pinocchio::integrate(plant.pin_model(), q, dq, q2);
    vs[1] = v2;
    v2 = v + h2 * a[1]; Z2 = Z + h2 * zr[1]; W2 = W + h2 * wr[1];
    if ((code = stage(2, t + h2, q2, v2, Z2, W2, refs.row(1).transpose())) < 0) return code;
    // stage 4
    dq = dt * v2;
    pinocchio::integrate(plant.pin_model(), q, dq, q2);
    vs[2] = v2;
    v2 = v + dt * a[2]; Z2 = Z + dt * zr[2]; W2 = W + dt * wr[2];
    if ((code = stage(3, t + dt, q2, v2, Z2, W2, refs.row(2).transpose())) < 0) return code;
    // the update
    const double h6 = dt / 6.0;
    dq = h6 * (v + 2 * vs[1] + 2 * vs[2] + v2);
    pinocchio::integrate(plant.pin_model(), q, dq, q2);
    v2 = v + h6 * (a[0] + 2 * a[1] + 2 * a[2] + a[3]);
    Z2 = Z + h6 * (zr[0] + 2 * zr[1] + 2 * zr[2] + zr[3]);
    W2 = W + h6 * (wr[0] + 2 * wr[1] + 2 * wr[2] + wr[3]);
    if (!q2.allFinite() || !v2.allFinite() || !Z2.allFinite() || !W2.allFinite())
      return PLANT_NON_FINITE;
    q = q2; v = v2; Z = Z2; W = W2;
    return 0;
  }

  // the motion sample `out` (a tuple (q_D, qd_D, qdd_D) of float64 vectors nq, nv, nv) into
  // row `row` of refs; false (nothing else done) for anything else, or a non-finite value
  bool put_sample(int row, bp::object out)
  {
    if (!attached || row < 0 || row > 2) throw std::invalid_argument("bad refs row");
    PyObject * o = out.ptr();
    if (!PyTuple_Check(o) || PyTuple_GET_SIZE(o) != 3) return false;
    Input iq(PyTuple_GET_ITEM(o, 0), nq), iv(PyTuple_GET_ITEM(o, 1), nv),
      ia(PyTuple_GET_ITEM(o, 2), nv);
    if (!iq.ok || !iv.ok || !ia.ok) return false;
    if (!iq.map().allFinite() || !iv.map().allFinite() || !ia.map().allFinite()) return false;
    double * r = B + sections[index.at("refs")].off + row * (nq + 2 * nv);
    VMap(r, nq) = iq.map();
    VMap(r + nq, nv) = iv.map();
    VMap(r + nq + nv, nv) = ia.map();
    return true;
  }

  // the arrays of a motionforce.log.LogBuffer, in the order of LogField (None: a field the
  // log does not keep), and the effort limits of its `saturated` column: rk4's record is
  // then written into a row of them directly (one call instead of a Python write per field)
  void bind_log(bp::list arrays, const VectorXd & effort_)
  {
    const int sizes[LOG_FIELDS] = {1, nq, nv, nv, k, k, k, l, l, l, m, m, m, 1, 3, mc,
                                   nv, 1, 1, 1, k};
    if (bp::len(arrays) != LOG_FIELDS) throw std::invalid_argument("bind_log: 21 arrays");
    if (effort_.size() != nv) throw std::invalid_argument("bind_log: effort must have nv");
    release_log();
    for (int f = 0; f < LOG_FIELDS; ++f) {
      LogField & L = log_fields[f];
      bp::object a = arrays[f];
      L.held = false;
      if (a.is_none()) continue;
      if (PyObject_GetBuffer(a.ptr(), &L.view,
                             PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0)
        bp::throw_error_already_set();
      L.held = true;
      const std::string fmt = L.view.format ? L.view.format : "";
      L.is_bool = fmt == "?";
      const Py_ssize_t cols = L.view.ndim == 2 ? L.view.shape[1] : 1;
      if ((fmt != "d" && !L.is_bool) || L.view.ndim < 1 || L.view.ndim > 2 ||
          cols != sizes[f] || (L.is_bool != (f == 16 || f == 17))) {
        release_log();
        throw std::invalid_argument("bind_log: an array of the wrong type or shape");
      }
      L.rows = static_cast<int>(L.view.shape[0]);
      L.cols = static_cast<int>(cols);
    }
    log_objects = arrays;
    effort = effort_;
    sat.resize(nv);
  }

private:
  static const int LOG_FIELDS = 21;
  struct LogField
  {
    Py_buffer view;
    bool held = false, is_bool = false;
    int rows = 0, cols = 0;
  };
  LogField log_fields[LOG_FIELDS];
  bp::object log_objects;
  VectorXd effort;

  void release_log()
  {
    for (auto & L : log_fields)
      if (L.held) {
        PyBuffer_Release(&L.view);
        L.held = false;
      }
  }
  void put_log(int f, int row, const double * x)
  {
    LogField & L = log_fields[f];
    if (!L.held || row >= L.rows) return;
    if (L.is_bool) {
      bool * out = static_cast<bool *>(L.view.buf) + static_cast<std::ptrdiff_t>(row) * L.cols;
      for (int j = 0; j < L.cols; ++j) out[j] = x[j] != 0.0;
    } else {
      std::copy(x, x + L.cols, static_cast<double *>(L.view.buf) + static_cast<std::ptrdiff_t>(row) * L.cols);
    }
  }
  void write_log(int row, double t, const VMap & q, const VMap & v)
  {
    put_log(0, row, &t);
    put_log(1, row, q.data());
    put_log(2, row, v.data());
    const double * tau = sec("tau").data();
    put_log(3, row, tau);
    put_log(4, row, sec("wrench").data());
    put_log(5, row, sec("wrench").data());
    put_log(6, row, sec("w_des").data());
    put_log(7, row, sec("e").data());
    put_log(8, row, sec("e_dot").data());
    put_log(9, row, sec("z").data());
    put_log(10, row, sec("lam").data());
    put_log(11, row, sec("h").data());
    put_log(12, row, sec("hdot").data());
    put_log(13, row, sec("motion_leak").data());
    put_log(14, row, sec("position").data());
    put_log(15, row, sec("dep").data());
    if (log_fields[16].held) {
      for (int j = 0; j < nv; ++j) sat[j] = std::abs(tau[j]) >= effort[j] ? 1.0 : 0.0;
      put_log(16, row, sat.data());
    }
    put_log(17, row, sec("in_contact").data());
    put_log(18, row, sec("penetration").data());
    put_log(19, row, sec("normal_force").data());
    put_log(20, row, sec("friction").data());
  }
  VectorXd sat;

  Kernel & kernel;
  Plant & plant;
  bool check;
  int nq, nv, k, m, mc, l;
  VectorXd zero_k, q2, v2, Z2, W2, dq;
  Py_buffer view;
  bool attached = false;
  double * B = nullptr;
  VectorXd a[4], zr[4], wr[4], vs[3];
  RMat gain;
  std::vector<Section> sections;
  std::map<std::string, int> index;
  int total = 0;

  void add(const std::string & name, int size)
  {
    index[name] = static_cast<int>(sections.size());
    sections.push_back(Section{name, total, size});
    total += size;
  }
  VMap sec(const char * name)
  {
    const Section & s = sections[index.at(name)];
    return VMap(B + s.off, s.size);
  }

  void fill_record()
  {
    sec("tau") = plant.tau;
    sec("wrench") = plant.wrench;
    sec("lam") = plant.lam;
    sec("h") = plant.h;
    sec("hdot") = plant.hdot;
    sec("position") = plant.ee_position();
    sec("w_des") = kernel.vec(Kernel::S_w_des);
    sec("e") = kernel.vec(Kernel::S_e);
    sec("e_dot") = kernel.vec(Kernel::S_e_dot);
    sec("z") = kernel.vec(Kernel::S_z);
    const VectorXd jw = kernel.mat(Kernel::S_J_E).transpose() * plant.wrench;
    sec("motion_leak")[0] = (kernel.mat(Kernel::S_J_g).transpose() * jw).norm();
    sec("dep") = kernel.vec(Kernel::S_dep);
    double in_contact, pen, normal;
    VMap fr = sec("friction");
    plant.summary(in_contact, pen, normal, fr);
    sec("in_contact")[0] = in_contact;
    sec("penetration")[0] = pen;
    sec("normal_force")[0] = normal;
    VMap rows = sec("rows_contact");
    plant.row_contact(rows);
  }
};

} // namespace mf
