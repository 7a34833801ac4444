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
// See parse() for the codes. A terms() call returns false where the Python constraint would
// raise (e.g. the end-effector at a sphere's centre): the caller then runs the Python law,
// which raises the package's error with its message.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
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

// the codes of the program (motionforce._compiled_constraints mirrors them)
enum Code
{
  PLANE = 1,            // params: offset, n (3)         h = n.p - offset
  SPHERE = 2,           // params: center (3), radius, sign
  CYLINDER = 3,         // params: see motionforce/constraints/cylinder.py
  CIRCLE = 4,           // params: see motionforce/constraints/circle.py
  AXIS_ALIGNMENT = 5,   // params: see motionforce/constraints/orientation.py
  FIXED_ORIENTATION = 6,
  STACK = 7,            // params: n_children; then the children
  MOVING = 8,           // params: motion code, motion params...; then the child
};

struct Constraint
{
  int m = 0;
  bool stationary = true;
  virtual ~Constraint() {}
  // the terms at placement (R, p) (world frame), time t (s) and twist nu; false: undefined
  // here (the Python constraint raises at this placement)
  virtual bool terms(const Mat3 & R, const Vec3 & p, double t, const Vec6 & nu, VRef h, GRef G,
                     VRef h_t, VRef c) const = 0;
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
  bool terms(const Mat3 &, const Vec3 & p, double, const Vec6 &, VRef h, GRef G, VRef h_t,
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

struct Stack : Constraint
{
  std::vector<std::unique_ptr<Constraint>> children;
  bool terms(const Mat3 & R, const Vec3 & p, double t, const Vec6 & nu, VRef h, GRef G,
             VRef h_t, VRef c) const override
  {
    int r = 0;
    for (const auto & ch : children) {
      const int k = ch->m;
      if (!ch->terms(R, p, t, nu, h.segment(r, k), G.middleRows(r, k), h_t.segment(r, k),
                     c.segment(r, k)))
        return false;
      r += k;
    }
    return true;
  }
};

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
    if (np != 4) throw std::invalid_argument("Plane: 4 parameters");
    return std::unique_ptr<Constraint>(new Plane(prm));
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
