#include "ikinqp/distance.h"

#include <ccd/ccd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace ikinqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// GJK stops when the lower and upper bounds on |v|^2 agree to this relative amount; curved
// supports (cylinder side) converge linearly, so this is also the iteration cap's purpose.
constexpr double kGjkRelTol = 1e-12;
constexpr int kGjkMaxIterations = 128;
// Below this |v| [m] the cores are taken as touching and the overlap path decides.
constexpr double kTouch = 1e-12;

bool is_swept(ShapeType t) {
  return t == ShapeType::kSphere || t == ShapeType::kCapsule;
}

double sign_or_zero(double x) {
  return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0);
}

// Support point of the shape in the world; core_only drops the radius of swept shapes (their
// core point or segment).
Eigen::Vector3d support(const Shape& s, bool core_only, const Eigen::Vector3d& dir) noexcept {
  const Eigen::Matrix3d& r = s.pose.linear();
  const Eigen::Vector3d& c = s.pose.translation();
  switch (s.type) {
    case ShapeType::kSphere:
    case ShapeType::kCapsule: {
      Eigen::Vector3d p = c;
      if (s.type == ShapeType::kCapsule) {
        p += (sign_or_zero(dir.dot(r.col(2))) * s.half_length) * r.col(2);
      }
      if (!core_only) {
        const double n = dir.norm();
        if (n > 0.0) p += (s.radius / n) * dir;
      }
      return p;
    }
    case ShapeType::kBox: {
      const Eigen::Vector3d dl = r.transpose() * dir;
      const Eigen::Vector3d sl(sign_or_zero(dl.x()) * s.half_extents.x(),
                               sign_or_zero(dl.y()) * s.half_extents.y(),
                               sign_or_zero(dl.z()) * s.half_extents.z());
      return c + r * sl;
    }
    case ShapeType::kCylinder: {
      const Eigen::Vector3d dl = r.transpose() * dir;
      const double radial = std::hypot(dl.x(), dl.y());
      Eigen::Vector3d sl(0.0, 0.0, sign_or_zero(dl.z()) * s.half_length);
      if (radial > 0.0) {
        sl.x() = s.radius * dl.x() / radial;
        sl.y() = s.radius * dl.y() / radial;
      }
      return c + r * sl;
    }
    case ShapeType::kHalfSpace:
      return c;
  }
  return c;
}

// ---- GJK -------------------------------------------------------------------------------------

// Zero-initialised: simplices are copied whole, unused slots included.
struct Vertex {
  Eigen::Vector3d w = Eigen::Vector3d::Zero();  // w = a - b: a point of A - B [m]
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // support point of A [m]
  Eigen::Vector3d b = Eigen::Vector3d::Zero();  // support point of B [m]
};

struct Simplex {
  std::array<Vertex, 4> v;
  std::array<double, 4> lambda{};
  int n = 0;
};

void set1(Simplex& s, const Vertex& a) {
  s.v[0] = a;
  s.lambda[0] = 1.0;
  s.n = 1;
}

void set2(Simplex& s, const Vertex& a, const Vertex& b, double t) {
  s.v[0] = a;
  s.v[1] = b;
  s.lambda[0] = 1.0 - t;
  s.lambda[1] = t;
  s.n = 2;
}

// Closest point of the segment [a, b] to the origin; the simplex is reduced to its support.
void closest_segment(const Vertex& a, const Vertex& b, Simplex& out) {
  const Eigen::Vector3d ab = b.w - a.w;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? -a.w.dot(ab) / len2 : 0.0;
  if (t <= 0.0) {
    set1(out, a);
  } else if (t >= 1.0) {
    set1(out, b);
  } else {
    set2(out, a, b, t);
  }
}

// Closest point of the triangle abc to the origin, by Voronoi regions (barycentric form).
void closest_triangle(const Vertex& va, const Vertex& vb, const Vertex& vc, Simplex& out) {
  const Eigen::Vector3d& a = va.w;
  const Eigen::Vector3d& b = vb.w;
  const Eigen::Vector3d& c = vc.w;
  const Eigen::Vector3d ab = b - a, ac = c - a;
  const double d1 = -ab.dot(a), d2 = -ac.dot(a);
  if (d1 <= 0.0 && d2 <= 0.0) return set1(out, va);
  const double d3 = -ab.dot(b), d4 = -ac.dot(b);
  if (d3 >= 0.0 && d4 <= d3) return set1(out, vb);
  const double vcc = d1 * d4 - d3 * d2;
  if (vcc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return set2(out, va, vb, d1 / (d1 - d3));
  const double d5 = -ab.dot(c), d6 = -ac.dot(c);
  if (d6 >= 0.0 && d5 <= d6) return set1(out, vc);
  const double vbb = d5 * d2 - d1 * d6;
  if (vbb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return set2(out, va, vc, d2 / (d2 - d6));
  const double vaa = d3 * d6 - d5 * d4;
  if (vaa <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return set2(out, vb, vc, (d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double sum = vaa + vbb + vcc;
  if (!(sum > 0.0)) {  // degenerate (collinear) triangle: its longest edge spans it
    const double lab = ab.squaredNorm(), lac = ac.squaredNorm(), lbc = (c - b).squaredNorm();
    if (lab >= lac && lab >= lbc) return closest_segment(va, vb, out);
    if (lac >= lbc) return closest_segment(va, vc, out);
    return closest_segment(vb, vc, out);
  }
  out.v[0] = va;
  out.v[1] = vb;
  out.v[2] = vc;
  out.lambda[1] = vbb / sum;
  out.lambda[2] = vcc / sum;
  out.lambda[0] = 1.0 - out.lambda[1] - out.lambda[2];
  out.n = 3;
}

Eigen::Vector3d simplex_point(const Simplex& s) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < s.n; ++i) {
    p += s.lambda[static_cast<std::size_t>(i)] * s.v[static_cast<std::size_t>(i)].w;
  }
  return p;
}

// True when the origin and d lie on opposite sides of the plane abc (or abc is degenerate).
bool origin_outside(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    const Eigen::Vector3d& d) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double sign_o = -a.dot(n);
  const double sign_d = (d - a).dot(n);
  return sign_o * sign_d <= 0.0;
}

// Closest point of the tetrahedron to the origin; returns false when the origin is inside.
bool closest_tetrahedron(const Simplex& s, Simplex& out) {
  const Vertex& a = s.v[0];
  const Vertex& b = s.v[1];
  const Vertex& c = s.v[2];
  const Vertex& d = s.v[3];
  const std::array<std::array<const Vertex*, 4>, 4> faces{
      {{&a, &b, &c, &d}, {&a, &c, &d, &b}, {&a, &d, &b, &c}, {&b, &d, &c, &a}}};
  double best = kInf;
  bool outside_any = false;
  for (const auto& f : faces) {
    if (!origin_outside(f[0]->w, f[1]->w, f[2]->w, f[3]->w)) continue;
    outside_any = true;
    Simplex cand;
    closest_triangle(*f[0], *f[1], *f[2], cand);
    const double dist2 = simplex_point(cand).squaredNorm();
    if (dist2 < best) {
      best = dist2;
      out = cand;
    }
  }
  return outside_any;
}

enum class GjkResult { kSeparated, kOverlap, kNotConverged };

struct ConvexArg {
  const Shape* shape;
  bool core_only;
};

Vertex make_vertex(const ConvexArg& A, const ConvexArg& B, const Eigen::Vector3d& v) {
  Vertex x;
  x.a = support(*A.shape, A.core_only, -v);
  x.b = support(*B.shape, B.core_only, v);
  x.w = x.a - x.b;
  return x;
}

// True when w is a vertex of s already: the search cannot move on.
bool is_repeated(const Simplex& s, const Vertex& w) {
  bool repeated = false;
  for (int i = 0; i < s.n; ++i) {
    repeated = repeated || (s.v[static_cast<std::size_t>(i)].w - w.w).squaredNorm() == 0.0;
  }
  return repeated;
}

// s with w added, reduced to the support of its point closest to the origin, in next; false when
// that is a tetrahedron holding the origin (next is then the whole tetrahedron).
bool next_simplex(const Simplex& s, const Vertex& w, Simplex& next) {
  switch (s.n) {
    case 1:
      closest_segment(s.v[0], w, next);
      return true;
    case 2:
      closest_triangle(s.v[0], s.v[1], w, next);
      return true;
    default: {
      Simplex tet = s;
      tet.v[3] = w;
      tet.n = 4;
      if (closest_tetrahedron(tet, next)) return true;
      next = tet;
      return false;
    }
  }
}

// Witness points on A and B: the simplex's weights applied to their support points.
void simplex_witnesses(const Simplex& s, Eigen::Vector3d& pa, Eigen::Vector3d& pb) {
  pa.setZero();
  pb.setZero();
  for (int i = 0; i < s.n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    pa += s.lambda[k] * s.v[k].a;
    pb += s.lambda[k] * s.v[k].b;
  }
}

// GJK distance between A and B: on kSeparated, pa/pb are the closest points.
GjkResult gjk(const ConvexArg& A, const ConvexArg& B, Eigen::Vector3d& pa, Eigen::Vector3d& pb,
              Simplex& s) {
  Eigen::Vector3d dir = A.shape->pose.translation() - B.shape->pose.translation();
  if (dir.squaredNorm() == 0.0) dir = Eigen::Vector3d::UnitX();
  set1(s, make_vertex(A, B, -dir));
  Eigen::Vector3d v = s.v[0].w;
  double vv = v.squaredNorm();
  GjkResult result = GjkResult::kNotConverged;
  for (int it = 0; it < kGjkMaxIterations; ++it) {
    if (vv <= kTouch * kTouch) {
      result = GjkResult::kOverlap;
      break;
    }
    const Vertex w = make_vertex(A, B, v);
    // Lower bound v.w/|v| meets the upper bound |v|: converged.
    if (vv - v.dot(w.w) <= kGjkRelTol * vv) {
      result = GjkResult::kSeparated;
      break;
    }
    if (is_repeated(s, w)) {
      result = GjkResult::kSeparated;
      break;
    }
    Simplex next;
    if (!next_simplex(s, w, next)) {
      s = next;
      result = GjkResult::kOverlap;
      break;
    }
    const Eigen::Vector3d vn = simplex_point(next);
    const double vvn = vn.squaredNorm();
    if (vvn >= vv) {  // no progress: rounding floor reached
      result = GjkResult::kSeparated;
      break;
    }
    s = next;
    v = vn;
    vv = vvn;
  }
  simplex_witnesses(s, pa, pb);
  return result;
}

// ---- EPA for overlapping shapes --------------------------------------------------------------
// Expanding polytope on A - B with fixed-size buffers (no heap): the face of the polytope
// closest to the origin converges to the minimal translation.

constexpr int kEpaMaxVertices = 96;
constexpr int kEpaMaxFaces = 2 * kEpaMaxVertices;
constexpr int kEpaMaxIterations = kEpaMaxVertices - 6;
constexpr double kEpaTol = 1e-10;  // [m] support gain below which the closest face is final

struct EpaFace {
  std::array<int, 3> v{};
  Eigen::Vector3d n = Eigen::Vector3d::Zero();  // unit, outward
  double dist = 0.0;                            // n . v0: distance of its plane to the origin
  bool alive = false;
};

// Edges of the faces one expansion removes, less those shared by two of them: the horizon.
// edge is filled up to n before any read; zeroing it every expansion would be wasted work.
// NOLINTNEXTLINE(cppcoreguidelines-pro-type-member-init)
struct EpaHorizon {
  std::array<std::array<int, 2>, kEpaMaxFaces> edge;
  int n = 0;

  // Adds edge a-b of a removed face, or drops its twin b-a (the face across is removed too).
  // False when the buffer is full.
  bool toggle(int a, int b) {
    for (int k = 0; k < n; ++k) {
      if (edge[static_cast<std::size_t>(k)][0] == b && edge[static_cast<std::size_t>(k)][1] == a) {
        edge[static_cast<std::size_t>(k)] = edge[static_cast<std::size_t>(--n)];
        return true;
      }
    }
    if (n >= kEpaMaxFaces) return false;
    edge[static_cast<std::size_t>(n++)] = {a, b};
    return true;
  }
};

struct Epa {
  std::array<Vertex, kEpaMaxVertices> vert;
  std::array<EpaFace, kEpaMaxFaces> face;
  int nv = 0, nf = 0;
  Eigen::Vector3d interior = Eigen::Vector3d::Zero();

  bool add_face(int i, int j, int k) {
    if (nf >= kEpaMaxFaces) return false;
    EpaFace& f = face[static_cast<std::size_t>(nf++)];
    const Eigen::Vector3d& a = vert[static_cast<std::size_t>(i)].w;
    const Eigen::Vector3d& b = vert[static_cast<std::size_t>(j)].w;
    const Eigen::Vector3d& c = vert[static_cast<std::size_t>(k)].w;
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!(len > 0.0)) {  // degenerate sliver: keep it out of the search
      f.alive = false;
      return true;
    }
    n /= len;
    f.v = {i, j, k};
    if (n.dot(a - interior) < 0.0) {
      n = -n;
      f.v = {i, k, j};
    }
    f.n = n;
    f.dist = n.dot(a);
    f.alive = true;
    return true;
  }

  // Appends the point of A - B that is A's support along d less B's along -d.
  void add_support(const ConvexArg& A, const ConvexArg& B, const Eigen::Vector3d& d) {
    Vertex x;
    x.a = support(*A.shape, A.core_only, d);
    x.b = support(*B.shape, B.core_only, -d);
    x.w = x.a - x.b;
    vert[static_cast<std::size_t>(nv++)] = x;
  }

  // The steps of epa(), defined below in the order it runs them.
  bool init(const ConvexArg& A, const ConvexArg& B, const Simplex& s);
  bool grow_to_triangle(const ConvexArg& A, const ConvexArg& B);
  int expand(const ConvexArg& A, const ConvexArg& B);
  int closest_face() const;
  bool add_support_beyond(const ConvexArg& A, const ConvexArg& B, const EpaFace& closest);
  bool add_vertex(int wi);
  bool remove_visible(int wi, EpaHorizon& h);
  void compact();
  bool write_result(int best, DistanceResult& out) const;
};

// The initial polytope around the origin from the GJK simplex s: its tetrahedron, or a bipyramid
// over its triangle. False when it degenerates.
bool Epa::init(const ConvexArg& A, const ConvexArg& B, const Simplex& s) {
  for (int i = 0; i < s.n; ++i)
    vert[static_cast<std::size_t>(nv++)] = s.v[static_cast<std::size_t>(i)];
  if (!grow_to_triangle(A, B)) return false;
  if (nv == 3) {
    // Triangle: a bipyramid over it along both normals contains the origin strictly.
    const Eigen::Vector3d n = (vert[1].w - vert[0].w).cross(vert[2].w - vert[0].w);
    if (!(n.squaredNorm() > 0.0)) return false;
    add_support(A, B, n);
    add_support(A, B, -n);
    for (int i = 0; i < 5; ++i) interior += vert[static_cast<std::size_t>(i)].w / 5.0;
    const std::array<std::array<int, 3>, 6> faces{
        {{0, 1, 3}, {1, 2, 3}, {2, 0, 3}, {0, 1, 4}, {1, 2, 4}, {2, 0, 4}}};
    for (const auto& f : faces) add_face(f[0], f[1], f[2]);
  } else {
    for (int i = 0; i < 4; ++i) interior += vert[static_cast<std::size_t>(i)].w / 4.0;
    const std::array<std::array<int, 3>, 4> faces{{{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}}};
    for (const auto& f : faces) add_face(f[0], f[1], f[2]);
  }
  return true;
}

// Blows a point or a segment up to a triangle: supports along the axes and around the segment.
// False when the segment has no length.
bool Epa::grow_to_triangle(const ConvexArg& A, const ConvexArg& B) {
  if (nv == 1) {
    add_support(A, B, Eigen::Vector3d::UnitX());
    if ((vert[1].w - vert[0].w).squaredNorm() < 1e-24) {
      nv = 1;
      add_support(A, B, -Eigen::Vector3d::UnitX());
    }
  }
  if (nv == 2) {
    const Eigen::Vector3d axis = vert[1].w - vert[0].w;
    if (!(axis.squaredNorm() > 0.0)) return false;
    const Eigen::Vector3d u = axis.unitOrthogonal();
    add_support(A, B, u);
    if ((vert[2].w - vert[0].w).cross(axis).squaredNorm() < 1e-24 * axis.squaredNorm()) {
      nv = 2;
      add_support(A, B, -u);
    }
  }
  return true;
}

// Pushes the closest face out to the boundary of A - B until it stops moving. Returns the index
// of the closest face of the final polytope, -1 when no face is left or a buffer runs out.
int Epa::expand(const ConvexArg& A, const ConvexArg& B) {
  for (int iter = 0; iter < kEpaMaxIterations; ++iter) {
    const int best = closest_face();
    if (best < 0) return -1;
    const EpaFace closest = face[static_cast<std::size_t>(best)];
    if (nv >= kEpaMaxVertices) return best;
    if (!add_support_beyond(A, B, closest)) return best;
    if (!add_vertex(nv - 1)) return -1;
  }
  // Out of iterations: the last step replaced the face found before it (and compacted the
  // faces), so the closest face is looked up again.
  return closest_face();
}

// Index of the live face closest to the origin; -1 when there is none.
int Epa::closest_face() const {
  int best = -1;
  for (int f = 0; f < nf; ++f) {
    const EpaFace& fc = face[static_cast<std::size_t>(f)];
    if (fc.alive && (best < 0 || fc.dist < face[static_cast<std::size_t>(best)].dist)) best = f;
  }
  return best;
}

// Appends the support point of A - B along the closest face's normal; false (and nothing added)
// when it lies less than kEpaTol beyond that face: the face is final.
bool Epa::add_support_beyond(const ConvexArg& A, const ConvexArg& B, const EpaFace& closest) {
  add_support(A, B, closest.n);
  const Vertex& w = vert[static_cast<std::size_t>(nv - 1)];
  if (closest.n.dot(w.w) - closest.dist < kEpaTol) {
    --nv;
    return false;
  }
  return true;
}

// Replaces the faces that see vertex wi by a fan from wi over their horizon. False when a buffer
// runs out.
bool Epa::add_vertex(int wi) {
  EpaHorizon h;
  if (!remove_visible(wi, h)) return false;
  compact();
  for (int k = 0; k < h.n; ++k) {
    if (!add_face(h.edge[static_cast<std::size_t>(k)][0], h.edge[static_cast<std::size_t>(k)][1],
                  wi))
      return false;
  }
  return true;
}

// Kills the faces that see vertex wi; their edges not shared between them form the horizon h.
// False when h is full.
bool Epa::remove_visible(int wi, EpaHorizon& h) {
  const Eigen::Vector3d& w = vert[static_cast<std::size_t>(wi)].w;
  for (int f = 0; f < nf; ++f) {
    EpaFace& fc = face[static_cast<std::size_t>(f)];
    if (!fc.alive) continue;
    if (fc.n.dot(w - vert[static_cast<std::size_t>(fc.v[0])].w) <= 0.0) continue;
    fc.alive = false;
    for (int e = 0; e < 3; ++e) {
      if (!h.toggle(fc.v[static_cast<std::size_t>(e)], fc.v[static_cast<std::size_t>((e + 1) % 3)]))
        return false;
    }
  }
  return true;
}

// Compacts the dead faces away so the face buffer lasts.
void Epa::compact() {
  int kept = 0;
  for (int f = 0; f < nf; ++f) {
    if (face[static_cast<std::size_t>(f)].alive)
      face[static_cast<std::size_t>(kept++)] = face[static_cast<std::size_t>(f)];
  }
  nf = kept;
}

// Depth, normal and witness points from face best: the origin's projection on it, with its
// barycentric coordinates carried over to A and B. False when the face is degenerate.
bool Epa::write_result(int best, DistanceResult& out) const {
  const EpaFace& f = face[static_cast<std::size_t>(best)];
  // Barycentric coordinates of the origin's projection dist * n on the closest face.
  const Eigen::Vector3d& a = vert[static_cast<std::size_t>(f.v[0])].w;
  const Eigen::Vector3d& b = vert[static_cast<std::size_t>(f.v[1])].w;
  const Eigen::Vector3d& c = vert[static_cast<std::size_t>(f.v[2])].w;
  const Eigen::Vector3d q = f.dist * f.n;
  const Eigen::Vector3d v0 = b - a, v1 = c - a, v2 = q - a;
  const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1);
  const double d20 = v2.dot(v0), d21 = v2.dot(v1);
  const double den = d00 * d11 - d01 * d01;
  if (!(den > 0.0)) return false;
  const double l1 = (d11 * d20 - d01 * d21) / den, l2 = (d00 * d21 - d01 * d20) / den;
  const double l0 = 1.0 - l1 - l2;
  const Vertex& va = vert[static_cast<std::size_t>(f.v[0])];
  const Vertex& vb = vert[static_cast<std::size_t>(f.v[1])];
  const Vertex& vc = vert[static_cast<std::size_t>(f.v[2])];
  out.point_a = l0 * va.a + l1 * vb.a + l2 * vc.a;
  out.point_b = l0 * va.b + l1 * vb.b + l2 * vc.b;
  // The polytope point dist * n of A - B: translating A by -dist * n makes them touch.
  out.distance = -f.dist;
  out.normal = -f.n;
  // Re-impose p_a = p_b + d n exactly around the midpoint (rounding in the barycentrics).
  const Eigen::Vector3d mid = 0.5 * (out.point_a + out.point_b);
  out.point_a = mid + 0.5 * out.distance * out.normal;
  out.point_b = mid - 0.5 * out.distance * out.normal;
  return true;
}

// Grows a GJK simplex that contains the origin (possibly on its boundary) into a polytope with
// the origin inside, then expands it. Returns false when the buffers run out or it degenerates.
bool epa(const ConvexArg& A, const ConvexArg& B, const Simplex& s, DistanceResult& out) {
  static_assert(kEpaMaxVertices >= 8);
  Epa p;
  if (!p.init(A, B, s)) return false;
  const int best = p.expand(A, B);
  return best >= 0 && p.write_result(best, out);
}

// ---- libccd MPR for overlapping shapes -------------------------------------------------------

void ccd_support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const auto* shape = static_cast<const Shape*>(obj);
  const Eigen::Vector3d p =
      support(*shape, false, Eigen::Vector3d(dir->v[0], dir->v[1], dir->v[2]));
  out->v[0] = p.x();
  out->v[1] = p.y();
  out->v[2] = p.z();
}

void ccd_center(const void* obj, ccd_vec3_t* out) {
  const auto* shape = static_cast<const Shape*>(obj);
  const Eigen::Vector3d& c = shape->pose.translation();
  out->v[0] = c.x();
  out->v[1] = c.y();
  out->v[2] = c.z();
}

// Fallback when EPA gives up (buffers exhausted, degenerate polytope). MPR needs no heap (libccd's
// GJK+EPA allocates its polytope); its depth is along the portal direction, an over-estimate.
bool mpr_penetration(const Shape& a, const Shape& b, DistanceResult& out) {
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = ccd_support;
  ccd.support2 = ccd_support;
  ccd.center1 = ccd_center;
  ccd.center2 = ccd_center;
  ccd.max_iterations = 200;
  ccd.mpr_tolerance = 1e-10;
  ccd_real_t depth = 0.0;
  ccd_vec3_t dir, pos;
  if (ccdMPRPenetration(&a, &b, &ccd, &depth, &dir, &pos) != 0) return false;
  // libccd: translating B by depth * dir separates them, so the normal from B to A is -dir.
  out.normal = -Eigen::Vector3d(dir.v[0], dir.v[1], dir.v[2]).normalized();
  out.distance = -depth;
  const Eigen::Vector3d mid(pos.v[0], pos.v[1], pos.v[2]);
  out.point_a = mid + 0.5 * out.distance * out.normal;
  out.point_b = mid - 0.5 * out.distance * out.normal;
  return true;
}

// ---- closed forms ----------------------------------------------------------------------------

void core_segment(const Shape& s, Eigen::Vector3d& p0, Eigen::Vector3d& p1) {
  const Eigen::Vector3d half = s.type == ShapeType::kCapsule
                                   ? Eigen::Vector3d(s.half_length * s.pose.linear().col(2))
                                   : Eigen::Vector3d::Zero();
  p0 = s.pose.translation() - half;
  p1 = s.pose.translation() + half;
}

// A unit vector orthogonal to the segment directions when the cores coincide: any normal gives
// the right distance; this one is deterministic.
Eigen::Vector3d fallback_normal(const Shape& a, const Shape& b) {
  const Shape& s = a.type == ShapeType::kCapsule ? a : b;
  if (s.type != ShapeType::kCapsule) return Eigen::Vector3d::UnitZ();
  return s.pose.linear().col(0);
}

void swept_swept(const Shape& a, const Shape& b, DistanceResult& out) {
  Eigen::Vector3d a0, a1, b0, b1;
  core_segment(a, a0, a1);
  core_segment(b, b0, b1);
  double s = 0.0, t = 0.0;
  closest_segment_segment(a0, a1, b0, b1, s, t);
  const Eigen::Vector3d ca = a0 + s * (a1 - a0);
  const Eigen::Vector3d cb = b0 + t * (b1 - b0);
  const Eigen::Vector3d v = ca - cb;
  const double len = v.norm();
  out.normal = len > kTouch ? Eigen::Vector3d(v / len) : fallback_normal(a, b);
  out.distance = len - a.radius - b.radius;
  out.point_a = ca - a.radius * out.normal;
  out.point_b = cb + b.radius * out.normal;
  out.status = DistanceStatus::kOk;
}

// X (any non-half-space) against half-space h; X is A when x_is_a.
void halfspace_pair(const Shape& x, const Shape& h, bool x_is_a, DistanceResult& out) {
  const Eigen::Vector3d n = h.pose.linear().col(2);
  const Eigen::Vector3d deepest = support(x, false, -n);
  const double d = n.dot(deepest - h.pose.translation());
  const Eigen::Vector3d on_plane = deepest - d * n;
  out.distance = d;
  out.point_a = x_is_a ? deepest : on_plane;
  out.point_b = x_is_a ? on_plane : deepest;
  out.normal = x_is_a ? n : Eigen::Vector3d(-n);
  out.status = DistanceStatus::kOk;
}

void convex_pair(const Shape& a, const Shape& b, DistanceResult& out) {
  const bool sa = is_swept(a.type), sb = is_swept(b.type);
  const ConvexArg A{&a, sa}, B{&b, sb};
  Eigen::Vector3d pa, pb;
  Simplex simplex;
  const GjkResult r = gjk(A, B, pa, pb, simplex);
  if (r != GjkResult::kOverlap) {
    const Eigen::Vector3d v = pa - pb;
    const double len = v.norm();
    out.normal = len > 0.0 ? Eigen::Vector3d(v / len) : Eigen::Vector3d::UnitZ();
    const double ra = sa ? a.radius : 0.0, rb = sb ? b.radius : 0.0;
    out.distance = len - ra - rb;
    out.point_a = pa - ra * out.normal;
    out.point_b = pb + rb * out.normal;
    out.status = r == GjkResult::kSeparated ? DistanceStatus::kOk : DistanceStatus::kFailed;
    return;
  }
  // Overlap: the cores of swept shapes overlap, so do the full shapes; run EPA on the full shapes
  // from a GJK simplex that encloses the origin.
  const ConvexArg fa{&a, false}, fb{&b, false};
  if (sa || sb) gjk(fa, fb, pa, pb, simplex);
  if (epa(fa, fb, simplex, out)) {
    out.status = DistanceStatus::kOk;
    return;
  }
  if (mpr_penetration(a, b, out)) {
    out.status = DistanceStatus::kOk;
    return;
  }
  // Touching within rounding: MPR sees no overlap and GJK sees none either.
  out.distance = 0.0;
  out.point_a = pa;
  out.point_b = pb;
  const Eigen::Vector3d c = a.pose.translation() - b.pose.translation();
  out.normal = c.norm() > 0.0 ? Eigen::Vector3d(c.normalized()) : Eigen::Vector3d::UnitZ();
  out.status = DistanceStatus::kOk;
}

}  // namespace

const char* distance_status_name(DistanceStatus status) noexcept {
  switch (status) {
    case DistanceStatus::kOk:
      return "ok";
    case DistanceStatus::kUnsupported:
      return "unsupported";
    case DistanceStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

void closest_segment_segment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                             const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, double& s,
                             double& t) noexcept {
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  // Relative threshold for "zero length": 1e-24 m^2 and below is a point at any scale here.
  constexpr double kZero = 1e-24;
  if (a <= kZero && e <= kZero) {
    s = t = 0.0;
    return;
  }
  if (a <= kZero) {
    s = 0.0;
    t = std::clamp(f / e, 0.0, 1.0);
    return;
  }
  const double c = d1.dot(r);
  if (e <= kZero) {
    t = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
    return;
  }
  const double b = d1.dot(d2);
  const double denom = a * e - b * b;  // >= 0; ~0 when parallel
  // Parallel: any s gives a closest pair after the clamps below; take the middle of the overlap
  // of the two projections so the witness points move continuously.
  if (denom > 1e-14 * a * e) {
    s = std::clamp((b * f - c * e) / denom, 0.0, 1.0);
  } else {
    // Project q0, q1 onto p's line: parameters of the overlap interval.
    const double u0 = std::clamp(-c / a, 0.0, 1.0);
    const double u1 = std::clamp((b - c) / a, 0.0, 1.0);
    s = 0.5 * (u0 + u1);
  }
  t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1.0) {
    t = 1.0;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
}

Shape world_shape(const Shape& shape, const Eigen::Isometry3d& body) noexcept {
  Shape w = shape;
  w.pose.linear().noalias() = body.linear() * shape.pose.linear();
  w.pose.translation().noalias() = body.linear() * shape.pose.translation();
  w.pose.translation() += body.translation();
  return w;
}

double bounding_radius(const Shape& s) noexcept {
  switch (s.type) {
    case ShapeType::kSphere:
      return s.radius;
    case ShapeType::kCapsule:
      return s.half_length + s.radius;
    case ShapeType::kBox:
      return s.half_extents.norm();
    case ShapeType::kCylinder:
      return std::hypot(s.radius, s.half_length);
    case ShapeType::kHalfSpace:
      return kInf;
  }
  return kInf;
}

Eigen::Vector3d support_point(const Shape& shape, const Eigen::Vector3d& dir) noexcept {
  return support(shape, false, dir);
}

DistanceStatus signed_distance(const Shape& a, const Shape& b, DistanceResult& out) noexcept {
  const bool ha = a.type == ShapeType::kHalfSpace, hb = b.type == ShapeType::kHalfSpace;
  if (ha && hb) {
    out.distance = -kInf;
    out.status = DistanceStatus::kUnsupported;
  } else if (hb) {
    halfspace_pair(a, b, true, out);
  } else if (ha) {
    halfspace_pair(b, a, false, out);
  } else if (is_swept(a.type) && is_swept(b.type)) {
    swept_swept(a, b, out);
  } else {
    convex_pair(a, b, out);
  }
  return out.status;
}

DistanceStatus signed_distance(const Shape& a, const Eigen::Isometry3d& body_a, const Shape& b,
                               const Eigen::Isometry3d& body_b, DistanceResult& out) noexcept {
  return signed_distance(world_shape(a, body_a), world_shape(b, body_b), out);
}

}  // namespace ikinqp
