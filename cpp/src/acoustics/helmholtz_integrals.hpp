#pragma once
// Integrals of the Helmholtz kernels over one flat panel, seen from one point (private to
// the acoustics module). G(x, y) = e^{ikr} / (4 pi r), r = |y - x|, time convention
// e^{-i omega t}.

#include <Eigen/Core>
#include <complex>
#include <vector>

#include "beltcore/acoustics/surface_mesh.hpp"

namespace beltcore::acoustics_detail {

using Complex = std::complex<double>;

// The four integrals over a panel Y seen from x (normal n_x):
//   single  = int_Y G dS_y            (S)
//   dlp     = int_Y dG/dn_y dS_y      (K)
//   adlp    = int_Y dG/dn_x dS_y      (K')
//   hyper   = int_Y d2G/dn_x dn_y dS_y (D; finite part when x lies on Y)
struct KernelIntegrals {
  Complex single{0.0, 0.0};
  Complex dlp{0.0, 0.0};
  Complex adlp{0.0, 0.0};
  Complex hyper{0.0, 0.0};

  KernelIntegrals& operator+=(const KernelIntegrals& o) {
    single += o.single;
    dlp += o.dlp;
    adlp += o.adlp;
    hyper += o.hyper;
    return *this;
  }
};

// Which integrals to compute: S and K always; K' and D for Burton-Miller.
enum class KernelSet { kSingleDouble, kAll };

// A quadrature point on a panel: position (m) and weight (m^2).
struct SurfacePoint {
  Eigen::Vector3d y;
  double weight;
};

// A panel prepared for integration: its triangles (one, or two for a quadrilateral) and
// two precomputed Gauss rules, for far distances (3 points on a triangle, degree 2; 2 x 2
// on a quadrilateral, degree 3) and intermediate ones (7 points, degree 5; 3 x 3).
struct PreparedPanel {
  Panel panel;
  std::vector<std::array<Eigen::Vector3d, 3>> triangles;
  std::vector<SurfacePoint> far_rule;
  std::vector<SurfacePoint> mid_rule;
};

PreparedPanel prepare_panel(const Panel& panel);

// Integrals over `source` seen from x (normal nx), x not on the panel. The rule follows
// the distance d from x to the panel centroid and the panel size h: d > 4h (and kh < 1):
// the far rule; d > 2h: the intermediate rule; closer: the panel's triangles are split in
// four, recursively, each child by the same test (3 or 7 points on each leaf).
KernelIntegrals regular_integrals(const PreparedPanel& source, const Eigen::Vector3d& x,
                                  const Eigen::Vector3d& nx, double k, KernelSet set);

// Integrals over a panel from its own centroid: polar coordinates about the centroid,
// exact in the radius, Gauss-Legendre in the angle. K = K' = 0 on a flat panel; S weakly
// singular; D in Hadamard's finite part.
KernelIntegrals self_integrals(const Panel& panel, double k);

}  // namespace beltcore::acoustics_detail
