#include "helmholtz_integrals.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace beltcore::acoustics_detail {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInvFourPi = 1.0 / (4.0 * kPi);
// Distance-to-size ratios that pick the rule (see regular_integrals).
constexpr double kDistantRatio = 12.0;
constexpr double kFarRatio = 4.0;
constexpr double kNearRatio = 2.0;
constexpr int kMaxDepth = 12;

// Symmetric Gauss rules on a triangle: barycentric coordinates and weights (sum 1).
// Degree 2 (Strang and Fix, 1973, table 4.1) and degree 5 (Radon's 7-point rule).
struct TriangleRule {
  double l1, l2, w;
};
constexpr TriangleRule kRule3[3] = {{2.0 / 3.0, 1.0 / 6.0, 1.0 / 3.0},
                                    {1.0 / 6.0, 2.0 / 3.0, 1.0 / 3.0},
                                    {1.0 / 6.0, 1.0 / 6.0, 1.0 / 3.0}};
constexpr double kA1 = 0.05971587178976982, kB1 = 0.47014206410511509, kW1 = 0.13239415278850619;
constexpr double kA2 = 0.79742698535308720, kB2 = 0.10128650732345633, kW2 = 0.12593918054482714;
constexpr TriangleRule kRule7[7] = {{1.0 / 3.0, 1.0 / 3.0, 0.225},
                                    {kA1, kB1, kW1},
                                    {kB1, kA1, kW1},
                                    {kB1, kB1, kW1},
                                    {kA2, kB2, kW2},
                                    {kB2, kA2, kW2},
                                    {kB2, kB2, kW2}};

// Gauss-Legendre, 8 points on [-1, 1].
constexpr double kGl8x[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                             -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                             0.7966664774136267,  0.9602898564975363};
constexpr double kGl8w[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                             0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                             0.2223810344533745, 0.1012285362903763};

template <std::size_t N>
void apply_rule(const std::array<Eigen::Vector3d, 3>& t, const TriangleRule (&rule)[N],
                std::vector<SurfacePoint>& out) {
  const double area = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).norm();
  for (const TriangleRule& q : rule) {
    const double l3 = 1.0 - q.l1 - q.l2;
    out.push_back({q.l1 * t[0] + q.l2 * t[1] + l3 * t[2], q.w * area});
  }
}

// Adds the kernels at one quadrature point y (weight w, normal ny) seen from x (normal nx):
//   G = e^{ikr}/(4 pi r); dG/dn_y = G (ikr - 1) (r.ny) / r^2; dG/dn_x = -G (ikr - 1) (r.nx) / r^2;
//   d2G/dn_x dn_y = G / r^2 [(1 - ikr) nx.ny - (3 - 3ikr - k^2 r^2) (r.nx)(r.ny) / r^2],
// r = y - x.
template <KernelSet kSet>
inline void add_point(const Eigen::Vector3d& x, const Eigen::Vector3d& nx, const Eigen::Vector3d& y,
                      const Eigen::Vector3d& ny, double w, double k, KernelIntegrals& sum) {
  // Real arithmetic throughout: std::complex products go through the NaN-aware __muldc3.
  const Eigen::Vector3d r = y - x;
  const double r2 = r.squaredNorm();
  const double inv_r2 = 1.0 / r2;
  const double rn = std::sqrt(r2);
  const double kr = k * rn;
  const double f = w * kInvFourPi / rn;
  const double gr = f * std::cos(kr);
  const double gi = f * std::sin(kr);
  sum.single += Complex(gr, gi);
  // t = G (ikr - 1) / r^2
  const double tr = -inv_r2 * (gr + gi * kr);
  const double ti = inv_r2 * (gr * kr - gi);
  const double rny = r.dot(ny);
  sum.dlp += Complex(tr * rny, ti * rny);
  if constexpr (kSet == KernelSet::kAll) {
    const double rnx = r.dot(nx);
    sum.adlp -= Complex(tr * rnx, ti * rnx);
    // G / r^2 [(1 - ikr) nn - (3 - 3ikr - k^2 r^2) q], q = (r.nx)(r.ny) / r^2
    const double nn = nx.dot(ny);
    const double q = rnx * rny * inv_r2;
    const double br = nn - (3.0 - kr * kr) * q;
    const double bi = kr * (3.0 * q - nn);
    sum.hyper += Complex(inv_r2 * (gr * br - gi * bi), inv_r2 * (gr * bi + gi * br));
  }
}

template <KernelSet kSet>
void add_rule(const std::vector<SurfacePoint>& rule, const Eigen::Vector3d& ny,
              const Eigen::Vector3d& x, const Eigen::Vector3d& nx, double k, KernelIntegrals& sum) {
  for (const SurfacePoint& q : rule) add_point<kSet>(x, nx, q.y, ny, q.weight, k, sum);
}

double triangle_diameter(const std::array<Eigen::Vector3d, 3>& t) {
  return std::max({(t[1] - t[0]).norm(), (t[2] - t[1]).norm(), (t[0] - t[2]).norm()});
}

// A Gauss rule on one triangle, its points computed on the fly.
template <KernelSet kSet, std::size_t N>
void add_triangle_rule(const std::array<Eigen::Vector3d, 3>& t, const TriangleRule (&rule)[N],
                       const Eigen::Vector3d& ny, const Eigen::Vector3d& x,
                       const Eigen::Vector3d& nx, double k, KernelIntegrals& sum) {
  const double area = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).norm();
  for (const TriangleRule& q : rule) {
    const double l3 = 1.0 - q.l1 - q.l2;
    add_point<kSet>(x, nx, q.l1 * t[0] + q.l2 * t[1] + l3 * t[2], ny, q.w * area, k, sum);
  }
}

// One triangle, split recursively while x is within kNearRatio of its size.
template <KernelSet kSet>
void add_triangle(const std::array<Eigen::Vector3d, 3>& t, const Eigen::Vector3d& ny,
                  const Eigen::Vector3d& x, const Eigen::Vector3d& nx, double k, int depth,
                  KernelIntegrals& sum) {
  const Eigen::Vector3d centre = (t[0] + t[1] + t[2]) / 3.0;
  const double h = triangle_diameter(t);
  const double d = (centre - x).norm();
  if (d > kNearRatio * h || depth >= kMaxDepth) {
    if (d > kFarRatio * h && k * h < 1.0) {
      add_triangle_rule<kSet>(t, kRule3, ny, x, nx, k, sum);
    } else {
      add_triangle_rule<kSet>(t, kRule7, ny, x, nx, k, sum);
    }
    return;
  }
  const Eigen::Vector3d m01 = 0.5 * (t[0] + t[1]);
  const Eigen::Vector3d m12 = 0.5 * (t[1] + t[2]);
  const Eigen::Vector3d m20 = 0.5 * (t[2] + t[0]);
  add_triangle<kSet>({t[0], m01, m20}, ny, x, nx, k, depth + 1, sum);
  add_triangle<kSet>({m01, t[1], m12}, ny, x, nx, k, depth + 1, sum);
  add_triangle<kSet>({m20, m12, t[2]}, ny, x, nx, k, depth + 1, sum);
  add_triangle<kSet>({m01, m12, m20}, ny, x, nx, k, depth + 1, sum);
}

template <KernelSet kSet>
KernelIntegrals regular_impl(const PreparedPanel& source, const Eigen::Vector3d& x,
                             const Eigen::Vector3d& nx, double k) {
  KernelIntegrals sum;
  const Panel& p = source.panel;
  const double d = (p.centroid_m - x).norm();
  const double h = p.diameter_m;
  if (d > kDistantRatio * h && k * h < 0.5) {
    // The centroid rule: its error, of order (h / d)^2 / 24 times the kernel's second
    // derivatives relative to it, is below 0.1 % for the hypersingular kernel beyond
    // 12 panel sizes (and the phase k h across the panel small).
    add_point<kSet>(x, nx, p.centroid_m, p.normal, p.area_m2, k, sum);
  } else if (d > kFarRatio * h && k * h < 1.0) {
    add_rule<kSet>(source.far_rule, p.normal, x, nx, k, sum);
  } else if (d > kNearRatio * h) {
    add_rule<kSet>(source.mid_rule, p.normal, x, nx, k, sum);
  } else {
    for (const auto& t : source.triangles) add_triangle<kSet>(t, p.normal, x, nx, k, 0, sum);
  }
  return sum;
}

// Gauss-Legendre product rule on a planar convex quadrilateral through its bilinear map
// x(u, v), u, v in [-1, 1], weights |x_u x x_v| (exact for the bilinear Jacobian).
template <std::size_t N>
void apply_quad_rule(const Panel& q, const double (&nodes)[N], const double (&weights)[N],
                     std::vector<SurfacePoint>& out) {
  const Eigen::Vector3d& c0 = q.corners_m[0];
  const Eigen::Vector3d& c1 = q.corners_m[1];
  const Eigen::Vector3d& c2 = q.corners_m[2];
  const Eigen::Vector3d& c3 = q.corners_m[3];
  for (std::size_t a = 0; a < N; ++a) {
    for (std::size_t b = 0; b < N; ++b) {
      const double u = nodes[a], v = nodes[b];
      const Eigen::Vector3d x = 0.25 * ((1 - u) * (1 - v) * c0 + (1 + u) * (1 - v) * c1 +
                                        (1 + u) * (1 + v) * c2 + (1 - u) * (1 + v) * c3);
      const Eigen::Vector3d xu = 0.25 * ((1 - v) * (c1 - c0) + (1 + v) * (c2 - c3));
      const Eigen::Vector3d xv = 0.25 * ((1 - u) * (c3 - c0) + (1 + u) * (c2 - c1));
      out.push_back({x, weights[a] * weights[b] * xu.cross(xv).norm()});
    }
  }
}

constexpr double kGl2x[2] = {-0.57735026918962576, 0.57735026918962576};
constexpr double kGl2w[2] = {1.0, 1.0};
constexpr double kGl3x[3] = {-0.77459666924148338, 0.0, 0.77459666924148338};
constexpr double kGl3w[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};

}  // namespace

PreparedPanel prepare_panel(const Panel& panel) {
  // Triangles: 3 and 7 points. Quadrilaterals: 2 x 2 and 3 x 3 Gauss points (degree 3 and
  // 5), fewer than on its two triangles; the near rule splits it into the two triangles.
  PreparedPanel out;
  out.panel = panel;
  for (int c = 1; c + 1 < panel.corner_count; ++c) {
    out.triangles.push_back({panel.corners_m[0], panel.corners_m[c], panel.corners_m[c + 1]});
  }
  if (panel.corner_count == 4) {
    apply_quad_rule(panel, kGl2x, kGl2w, out.far_rule);
    apply_quad_rule(panel, kGl3x, kGl3w, out.mid_rule);
  } else {
    apply_rule(out.triangles[0], kRule3, out.far_rule);
    apply_rule(out.triangles[0], kRule7, out.mid_rule);
  }
  return out;
}

KernelIntegrals regular_integrals(const PreparedPanel& source, const Eigen::Vector3d& x,
                                  const Eigen::Vector3d& nx, double k, KernelSet set) {
  return set == KernelSet::kAll ? regular_impl<KernelSet::kAll>(source, x, nx, k)
                                : regular_impl<KernelSet::kSingleDouble>(source, x, nx, k);
}

KernelIntegrals self_integrals(const Panel& panel, double k) {
  // About the centroid x, each edge (a, b) spans the angles phi in [phi_a, phi_b] measured
  // from the foot of the perpendicular (length h) from x; the radius to the edge is
  // R(phi) = h / cos(phi). Radially, exactly:
  //   int_0^R G r dr          = (e^{ikR} - 1) / (4 pi i k),
  //   f.p. int_0^R d2G r dr   = -e^{ikR} / (4 pi R)   (d2G = e^{ikr}(1 - ikr)/(4 pi r^3) on
  //                                                    a flat panel, antiderivative -e^{ikr}/r)
  // plus ik/2 from the finite part at r -> 0 (2 pi (ik) / (4 pi)). The static parts
  // (R and -1/R) are integrated in phi in closed form, the smooth remainders by Gauss.
  KernelIntegrals out;
  const Eigen::Vector3d& x = panel.centroid_m;
  Complex single(0.0, 0.0);
  Complex hyper(0.0, 0.0);
  for (int c = 0; c < panel.corner_count; ++c) {
    const Eigen::Vector3d& a = panel.corners_m[c];
    const Eigen::Vector3d& b = panel.corners_m[(c + 1) % panel.corner_count];
    const Eigen::Vector3d u = (b - a).normalized();
    const double ta = (a - x).dot(u);
    const double tb = (b - x).dot(u);
    const double h = ((a - x) - ta * u).norm();
    // Static parts: int R dphi = h [asinh(t/h)], int dphi / R = [sin(phi)] / h.
    single += h * (std::asinh(tb / h) - std::asinh(ta / h));
    hyper -= (tb / std::hypot(tb, h) - ta / std::hypot(ta, h)) / h;
    // Remainders: (e^{ikR} - 1)/(ik) - R and -(e^{ikR} - 1)/R, smooth in phi.
    const double phi_a = std::atan2(ta, h);
    const double phi_b = std::atan2(tb, h);
    const double half = 0.5 * (phi_b - phi_a);
    const double mid = 0.5 * (phi_b + phi_a);
    for (int q = 0; q < 8; ++q) {
      const double phi = mid + half * kGl8x[q];
      const double R = h / std::cos(phi);
      const double kr = k * R;
      const double s = std::sin(0.5 * kr);
      const Complex e_minus_1(-2.0 * s * s, std::sin(kr));  // e^{ikR} - 1
      const double w = half * kGl8w[q];
      single += w * (e_minus_1 / Complex(0.0, k) - R);
      hyper -= w * e_minus_1 / R;
    }
  }
  out.single = single * kInvFourPi;
  out.hyper = hyper * kInvFourPi + Complex(0.0, 0.5 * k);
  return out;
}

}  // namespace beltcore::acoustics_detail
