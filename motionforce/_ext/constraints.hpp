// motionforce._cstep: the built-in contact constraints h(chi, t) = 0, compiled (issue 11).
//
// Each class computes the same terms as its Python twin in motionforce/constraints/ (the
// reference implementation; tests/test_compiled_constraints.py holds the two together on
// random placements, twists and times): h (m), G = dh/dchi (m x 6, LOCAL_WORLD_ALIGNED
// twist [pdot; omega]), h_t (m) and the drift c (m) with hddot = G nudot + c. Eigen only (no
// Pinocchio), so that this header compiles fast and stays independent of the pin build.
//
// A constraint reaches C++ as a "program": a flat float64 vector in prefix order, written
// by motionforce._compiled_constraints.encode() from the Python object:
//   [code, n_params, params..., (children for Stack / Moving)]
// See enum Code for the codes and their parameters, and parse() for the reader. A terms()
// call returns false where the Python constraint would raise (e.g. the end-effector at a
// sphere's centre, a non-finite twist) and wherever a term comes out non-finite: the caller
// then runs the Python law, which raises the package's error with its message.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace mf
{
typedef Eigen::Matrix<double, 6, 1> Vec6;
typedef Eigen::Vector3d Vec3;
typedef Eigen::Matrix3d Mat3;
typedef Eigen::Ref<Eigen::VectorXd> VRef;
// G is m x 6 row-major (the Python layout), written through a Ref with an outer stride so
// that a Stack can hand its children blocks of rows
typedef Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> GMat;
typedef Eigen::Ref<GMat, 0, Eigen::OuterStride<>> GRef;

// the codes of the program (motionforce._compiled_constraints mirrors them); the params of
// each node, in order (vectors in world axes, or the surface frame's axes inside a Moving):
enum Code
{
  PLANE = 1,             // offset, n (3)                      h = n.p - offset
  SPHERE = 2,            // center (3), radius, sign (+1 outside, -1 inside)
  CYLINDER = 3,          // point (3), unit axis (3), radius, sign (+1 outside, -1 inside)
  CIRCLE = 4,            // center (2), radius, sign (+1 inside, -1 outside), i, j (the
                         // plane's two world coordinates: xy 0 1, xz 0 2, yz 1 2)
  AXIS_ALIGNMENT = 5,    // unit tool axis a (3, local frame), t1 (3), t2 (3) (the basis)
  FIXED_ORIENTATION = 6, // target rotation Rt (9, row-major)
  STACK = 7,             // n_children; then the children
  MOVING = 8,            // motion code, motion params (see MotionCode); then the child
  CASADI = 9,            // m, stationary (0 / 1), the addresses of the two C functions that
                         // CasADi generated for a SymbolicConstraint (see GeneratedTerms)
};

// the motions of a MOVING node: [MOVING, n_params, motion code, motion params..., child]
enum MotionCode
{
  OSCILLATION = 1, // unit direction n (3), amplitude, angular frequency, phase
  ROTATION = 2,    // unit axis (3), point (3), rate
};

inline Mat3 skew(const Vec3 & w)
{
  Mat3 S;
  S << 0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0;
  return S;
}

// pinocchio::exp3 (Rodrigues, with its Taylor branch near zero), which Rotation uses
inline Mat3 exp3(const Vec3 & v)
{
  const double eps = std::numeric_limits<double>::epsilon();
  static const double taylor = std::pow(eps, 0.25);
  const double t2 = v.squaredNorm() + eps * eps;
  const double t = std::sqrt(t2);
  const double st = std::sin(t), ct0 = std::cos(t);
  const bool big = t > taylor;
  const double a_vxvx = big ? (1.0 - ct0) / t2 : 0.5 - t2 / 24.0;
  const double a_vx = big ? st / t : 1.0 - t2 / 6.0;
  const double ct = big ? ct0 : 1.0 - t2 / 2.0;
  Mat3 res = a_vxvx * v * v.transpose();
  res(0, 1) -= a_vx * v[2];
  res(1, 0) += a_vx * v[2];
  res(0, 2) += a_vx * v[1];
  res(2, 0) -= a_vx * v[1];
  res(1, 2) -= a_vx * v[0];
  res(2, 1) += a_vx * v[0];
  res.diagonal().array() += ct;
  return res;
}

struct Constraint
{
  int m = 0;
  bool stationary = true;
  virtual ~Constraint() {}
  // the terms at placement (R, p) (world frame), time t (s) and twist nu; false: undefined
  // here (the Python constraint raises at this placement: a non-finite twist, a singular
  // point of the surface) or a non-finite term
  bool terms(const Mat3 & R, const Vec3 & p, double t, const Vec6 & nu, VRef h, GRef G,
             VRef h_t, VRef c) const
  {
    if (!nu.allFinite()) return false; // Python: as_vector(twist) raises NonFiniteError
    if (!eval(R, p, t, nu, h, G, h_t, c)) return false;
    return h.allFinite() && G.allFinite() && h_t.allFinite() && c.allFinite();
  }
  // the terms without the finiteness checks of terms() (what a Stack or Moving composes)
  virtual bool eval(const Mat3 & R, const Vec3 & p, double t, const Vec6 & nu, VRef h,
                    GRef G, VRef h_t, VRef c) const = 0;
};

struct Plane : Constraint
{
  Vec3 n;
  double offset;
  Plane(const double * prm)
  {
    m = 1;
    offset = prm[0];
    n << prm[1], prm[2], prm[3];
  }
  bool eval(const Mat3 &, const Vec3 & p, double, const Vec6 &, VRef h, GRef G, VRef h_t,
            VRef c) const override
  {
    h[0] = n.dot(p) - offset;
    G.row(0).setZero();
    G.row(0).head<3>() = n.transpose();
    h_t[0] = 0.0;
    c[0] = 0.0;
    return true;
  }
};

// the round surfaces of motionforce/constraints/sphere.py and cylinder.py:
// h = sign (|P (p - point)| - r), with P = I for a sphere (centre `point`) and I - a a' for a
// cylinder (axis through `point` along a); drift = sign (|P v|^2 - (u . v)^2) / rho
struct RoundSurface : Constraint
{
  Vec3 point;
  Mat3 proj;
  double radius, sign;
  bool eval(const Mat3 &, const Vec3 & p, double, const Vec6 & nu, VRef h, GRef G, VRef h_t,
            VRef c) const override
  {
    const Vec3 e = proj * (p - point);
    const double rho = std::sqrt(e.dot(e));
    if (!(rho > 1e-12 * radius)) return false; // at the centre / on the axis: Python raises
    const Vec3 u = e / rho;
    const Vec3 v = nu.head<3>();
    const Vec3 pv = proj * v;
    const double uv = u.dot(v);
    h[0] = sign * (rho - radius);
    G.row(0).setZero();
    G.row(0).head<3>() = sign * u.transpose();
    h_t[0] = 0.0;
    c[0] = sign * (pv.dot(pv) - uv * uv) / rho;
    return true;
  }
};

struct Sphere : RoundSurface
{
  Sphere(const double * prm)
  {
    m = 1;
    point << prm[0], prm[1], prm[2];
    proj.setIdentity(); // P d = d exactly
    radius = prm[3];
    sign = prm[4];
  }
};

struct Cylinder : RoundSurface
{
  Cylinder(const double * prm)
  {
    m = 1;
    point << prm[0], prm[1], prm[2];
    const Vec3 a(prm[3], prm[4], prm[5]);
    proj = Mat3::Identity() - a * a.transpose();
    radius = prm[6];
    sign = prm[7];
  }
};

// motionforce/constraints/circle.py: h = sign (r^2 - dx^2 - dy^2) in the plane (i, j)
struct Circle : Constraint
{
  double cx, cy, radius, sign;
  int i, j;
  Circle(const double * prm)
  {
    m = 1;
    cx = prm[0];
    cy = prm[1];
    radius = prm[2];
    sign = prm[3];
    i = static_cast<int>(prm[4]);
    j = static_cast<int>(prm[5]);
    if (i < 0 || i > 2 || j < 0 || j > 2 || i == j)
      throw std::invalid_argument("Circle: plane indices must be two of 0, 1, 2");
  }
  bool eval(const Mat3 &, const Vec3 & p, double, const Vec6 & nu, VRef h, GRef G, VRef h_t,
            VRef c) const override
  {
    const double dx = p[i] - cx, dy = p[j] - cy;
    h[0] = sign * (radius * radius - dx * dx - dy * dy);
    G.row(0).setZero();
    G(0, i) = -2.0 * sign * dx;
    G(0, j) = -2.0 * sign * dy;
    h_t[0] = 0.0;
    c[0] = -2.0 * sign * (nu[i] * nu[i] + nu[j] * nu[j]);
    return true;
  }
};

// motionforce/constraints/orientation.py AxisAlignment: h = T (R a), T = [t1'; t2']
struct AxisAlignment : Constraint
{
  Vec3 a;
  Eigen::Matrix<double, 2, 3> T;
  AxisAlignment(const double * prm)
  {
    m = 2;
    a << prm[0], prm[1], prm[2];
    T << prm[3], prm[4], prm[5], prm[6], prm[7], prm[8];
  }
  bool eval(const Mat3 & R, const Vec3 &, double, const Vec6 & nu, VRef h, GRef G, VRef h_t,
            VRef c) const override
  {
    const Vec3 b = R * a;
    const Vec3 w = nu.tail<3>();
    h.head<2>() = T * b;
    G.leftCols<3>().setZero();
    G.rightCols<3>() = -T * skew(b); // row i: (b x t_i)'
    h_t.head<2>().setZero();
    c.head<2>() = (T * w) * w.dot(b) - w.dot(w) * (T * b);
    return true;
  }
};

// motionforce/constraints/orientation.py FixedOrientation: h = 2 g, g the Gibbs vector of
// F = R Rt'
struct FixedOrientation : Constraint
{
  Mat3 Rt;
  FixedOrientation(const double * prm)
  {
    m = 3;
    Rt << prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6], prm[7], prm[8];
  }
  bool eval(const Mat3 & R, const Vec3 &, double, const Vec6 & nu, VRef h, GRef G, VRef h_t,
            VRef c) const override
  {
    const Mat3 F = R * Rt.transpose();
    const double denom = 1.0 + F(0, 0) + F(1, 1) + F(2, 2);
    if (!(denom >= 1e-12)) return false; // a half turn from the target: Python raises
    const Vec3 g = Vec3(F(2, 1) - F(1, 2), F(0, 2) - F(2, 0), F(1, 0) - F(0, 1)) / denom;
    const Mat3 G_rot = Mat3::Identity() + g * g.transpose() - skew(g);
    const Vec3 w = nu.tail<3>();
    const Vec3 hd = G_rot * w;
    h.head<3>() = 2.0 * g;
    G.leftCols<3>().setZero();
    G.rightCols<3>() = G_rot;
    h_t.head<3>().setZero();
    c.head<3>() = 0.5 * (w.cross(hd) + hd * g.dot(w) + g * hd.dot(w));
    return true;
  }
};

struct Stack : Constraint
{
  std::vector<std::unique_ptr<Constraint>> children;
  bool eval(const Mat3 & R, const Vec3 & p, double t, const Vec6 & nu, VRef h, GRef G,
            VRef h_t, VRef c) const override
  {
    int r = 0;
    for (const auto & ch : children) {
      const int k = ch->m;
      if (!ch->eval(R, p, t, nu, h.segment(r, k), G.middleRows(r, k), h_t.segment(r, k),
                    c.segment(r, k)))
        return false;
      r += k;
    }
    return true;
  }
};

// the placement (Rs, ps), twist [vs; ws] and classical acceleration [as; alphas] of a
// surface frame at t (motionforce/constraints/motion.py: world axes, at the frame's origin)
struct MotionState
{
  Mat3 R;
  Vec3 p;
  Vec6 vel, acc;
};

struct Motion
{
  virtual ~Motion() {}
  virtual void state(double t, MotionState & s) const = 0;
};

// p_s = amplitude sin(w t + phase) n, R_s = I
struct Oscillation : Motion
{
  Vec3 n;
  double amplitude, w, phase;
  Oscillation(const double * prm)
  {
    n << prm[0], prm[1], prm[2];
    amplitude = prm[3];
    w = prm[4];
    phase = prm[5];
  }
  void state(double t, MotionState & s) const override
  {
    const double angle = w * t + phase;
    const double sn = std::sin(angle), cs = std::cos(angle);
    s.R.setIdentity();
    s.p = (amplitude * sn) * n;
    s.vel.head<3>() = (amplitude * w * cs) * n;
    s.vel.tail<3>().setZero();
    s.acc.head<3>() = (-amplitude * w * w * sn) * n;
    s.acc.tail<3>().setZero();
  }
};

// R_s = exp(rate t [axis]x), p_s = point - R_s point
struct Rotation : Motion
{
  Vec3 point, omega;
  Rotation(const double * prm)
  {
    const Vec3 axis(prm[0], prm[1], prm[2]);
    point << prm[3], prm[4], prm[5];
    omega = prm[6] * axis;
  }
  void state(double t, MotionState & s) const override
  {
    s.R = exp3(t * omega);
    const Vec3 arm = -(s.R * point); // p_s - point
    s.p = point + arm;
    s.vel.head<3>() = omega.cross(arm);
    s.vel.tail<3>() = omega;
    s.acc.head<3>() = omega.cross(Vec3(s.vel.head<3>()));
    s.acc.tail<3>().setZero();
  }
};

// motionforce/constraints/moving.py: h(chi, t) = child(M_s(t)^-1 chi, t); the child writes
// its terms (surface axes) into the outputs, which are then composed in place
struct Moving : Constraint
{
  std::unique_ptr<Motion> motion;
  std::unique_ptr<Constraint> child;
  bool eval(const Mat3 & R, const Vec3 & p, double t, const Vec6 & nu, VRef h, GRef G,
            VRef h_t, VRef c) const override
  {
    MotionState s;
    motion->state(t, s);
    const Vec3 vs = s.vel.head<3>(), ws = s.vel.tail<3>();
    const Vec3 as = s.acc.head<3>(), als = s.acc.tail<3>();
    const Vec3 d = p - s.p;
    const Vec3 ws_x_d = ws.cross(d);
    const Vec3 v = nu.head<3>(), w = nu.tail<3>();
    const Vec3 dv = v - vs;
    const Mat3 RsT = s.R.transpose();
    Vec6 nu_r0, nu_r, nudot_r; // in surface axes
    nu_r0.head<3>() = RsT * (-vs - ws_x_d);
    nu_r0.tail<3>() = RsT * (-ws);
    nu_r.head<3>() = RsT * (dv - ws_x_d);
    nu_r.tail<3>() = RsT * (w - ws);
    nudot_r.head<3>() =
      RsT * (-2.0 * ws.cross(dv) + ws.cross(ws_x_d) - as - als.cross(d));
    nudot_r.tail<3>() = RsT * (-ws.cross(w) - als);
    if (!child->eval(RsT * R, RsT * d, t, nu_r, h, G, h_t, c)) return false;
    for (int i = 0; i < m; ++i) {
      const Vec6 g = G.row(i).transpose(); // the child's G (surface axes)
      h_t[i] += g.dot(nu_r0);
      c[i] += g.dot(nudot_r);
      G.row(i).head<3>() = g.head<3>().transpose() * RsT;
      G.row(i).tail<3>() = g.tail<3>().transpose() * RsT;
    }
    return true;
  }
};

// motionforce/constraints/symbolic.py SymbolicConstraint: its all-terms function as C code
// generated by CasADi, compiled and loaded by SymbolicConstraint.compiled_terms(), which
// keeps the library loaded. The program carries the addresses of its two entry points
// (exact in a double: user-space addresses are < 2^53, checked by encode()):
//   int f(const double ** arg, double ** res, casadi_int * iw, double * w, int mem)
//   int f_work(casadi_int * sz_arg, casadi_int * sz_res, casadi_int * sz_iw, casadi_int * sz_w)
// (casadi_int is long long, checked in Python). f maps x = [vec R (9, column-major), p (3),
// t, nu (6)] to [h (m), G (6 m, row-major), h_t (m), drift (m)]; it returns nonzero on
// failure. The work arrays are sized once, here.
struct GeneratedTerms : Constraint
{
  typedef long long casadi_int;
  typedef int (*Eval)(const double **, double **, casadi_int *, double *, int);
  typedef int (*Work)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);
  Eval f = nullptr;
  // the work arrays of f (eval() is const for the callers; one Kernel per controller)
  mutable std::vector<const double *> arg;
  mutable std::vector<double *> res;
  mutable std::vector<casadi_int> iw;
  mutable std::vector<double> w, x, out;
  static std::uintptr_t address(double a)
  {
    if (!(a > 0.0 && a < 9007199254740992.0 && a == std::floor(a)))
      throw std::invalid_argument("SymbolicConstraint: bad function address");
    return static_cast<std::uintptr_t>(a);
  }
  GeneratedTerms(const double * prm)
  {
    if (!(prm[0] >= 1.0 && prm[0] == std::floor(prm[0])))
      throw std::invalid_argument("SymbolicConstraint: m must be a positive integer");
    m = static_cast<int>(prm[0]);
    stationary = prm[1] != 0.0;
    f = reinterpret_cast<Eval>(address(prm[2]));
    Work work = reinterpret_cast<Work>(address(prm[3]));
    casadi_int n_arg = 0, n_res = 0, n_iw = 0, n_w = 0;
    if (work(&n_arg, &n_res, &n_iw, &n_w) != 0 || n_arg < 1 || n_res < 1 || n_iw < 0 ||
        n_w < 0)
      throw std::invalid_argument("SymbolicConstraint: the work sizes of its C function");
    arg.assign(static_cast<size_t>(n_arg), nullptr);
    res.assign(static_cast<size_t>(n_res), nullptr);
    iw.assign(static_cast<size_t>(n_iw) + 1, 0);
    w.assign(static_cast<size_t>(n_w) + 1, 0.0);
    x.assign(19, 0.0);
    out.assign(static_cast<size_t>(9 * m), 0.0);
  }
  bool eval(const Mat3 & R, const Vec3 & p, double t, const Vec6 & nu, VRef h, GRef G,
            VRef h_t, VRef c) const override
  {
    Eigen::Map<Mat3>(x.data()) = R; // column-major, as vec R
    Eigen::Map<Vec3>(x.data() + 9) = p;
    x[12] = t;
    Eigen::Map<Vec6>(x.data() + 13) = nu;
    arg[0] = x.data();
    res[0] = out.data();
    if (f(arg.data(), res.data(), iw.data(), w.data(), 0) != 0) return false;
    const double * o = out.data();
    for (int i = 0; i < m; ++i) {
      h[i] = o[i];
      for (int j = 0; j < 6; ++j) G(i, j) = o[m + 6 * i + j];
      h_t[i] = o[7 * m + i];
      c[i] = o[8 * m + i];
    }
    return true;
  }
};

inline std::unique_ptr<Constraint> parse(const double *& it, const double * end);

// the motion of a MOVING node from its params [motion code, motion params...]
inline std::unique_ptr<Motion> parse_motion(const double * prm, int np)
{
  const int code = np >= 1 ? static_cast<int>(prm[0]) : 0;
  switch (code) {
  case OSCILLATION:
    if (np != 7) throw std::invalid_argument("Moving(Oscillation): 7 parameters");
    return std::unique_ptr<Motion>(new Oscillation(prm + 1));
  case ROTATION:
    if (np != 8) throw std::invalid_argument("Moving(Rotation): 8 parameters");
    return std::unique_ptr<Motion>(new Rotation(prm + 1));
  default:
    throw std::invalid_argument("constraint program: unknown motion code " +
                                std::to_string(code));
  }
}

template<class Kind>
std::unique_ptr<Constraint> leaf(const double * prm, int np, int expected, const char * name)
{
  if (np != expected)
    throw std::invalid_argument(std::string(name) + ": " + std::to_string(expected) +
                                " parameters");
  return std::unique_ptr<Constraint>(new Kind(prm));
}

// parse one node of a program starting at it (advanced past the node and its children)
inline std::unique_ptr<Constraint> parse(const double *& it, const double * end)
{
  if (end - it < 2) throw std::invalid_argument("constraint program: truncated node");
  const int code = static_cast<int>(it[0]);
  const int np = static_cast<int>(it[1]);
  if (np < 0 || end - it < 2 + np) throw std::invalid_argument("constraint program: bad size");
  const double * prm = it + 2;
  it += 2 + np;
  switch (code) {
  case PLANE:
    return leaf<Plane>(prm, np, 4, "Plane");
  case SPHERE:
    return leaf<Sphere>(prm, np, 5, "Sphere");
  case CYLINDER:
    return leaf<Cylinder>(prm, np, 8, "Cylinder");
  case CIRCLE:
    return leaf<Circle>(prm, np, 6, "Circle");
  case AXIS_ALIGNMENT:
    return leaf<AxisAlignment>(prm, np, 9, "AxisAlignment");
  case FIXED_ORIENTATION:
    return leaf<FixedOrientation>(prm, np, 9, "FixedOrientation");
  case STACK: {
    if (np != 1) throw std::invalid_argument("Stack: 1 parameter");
    std::unique_ptr<Stack> s(new Stack());
    const int n = static_cast<int>(prm[0]);
    for (int i = 0; i < n; ++i) {
      s->children.push_back(parse(it, end));
      s->m += s->children.back()->m;
      s->stationary = s->stationary && s->children.back()->stationary;
    }
    return std::unique_ptr<Constraint>(s.release());
  }
  case MOVING: {
    std::unique_ptr<Moving> mv(new Moving());
    mv->motion = parse_motion(prm, np);
    mv->child = parse(it, end);
    mv->m = mv->child->m;
    mv->stationary = false;
    return std::unique_ptr<Constraint>(mv.release());
  }
  case CASADI:
    return leaf<GeneratedTerms>(prm, np, 4, "SymbolicConstraint");
  default:
    throw std::invalid_argument("constraint program: unknown code " + std::to_string(code));
  }
}

inline std::unique_ptr<Constraint> parse_program(const Eigen::VectorXd & program)
{
  const double * it = program.data();
  const double * end = it + program.size();
  std::unique_ptr<Constraint> c = parse(it, end);
  if (it != end) throw std::invalid_argument("constraint program: trailing values");
  return c;
}

} // namespace mf
