#include "beltcore/acoustics/radiation_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <limits>
#include <utility>

#include <omp.h>

#include "beltcore/common/error.hpp"
#include "dense_lu.hpp"
#include "helmholtz_integrals.hpp"

namespace beltcore {

using acoustics_detail::Complex;
using acoustics_detail::DenseLu;
using acoustics_detail::KernelIntegrals;
using acoustics_detail::KernelSet;
using acoustics_detail::PreparedPanel;

namespace {

constexpr double kPi = 3.14159265358979323846;

void require_positive(const char* key, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw InputError(key, "must be finite and > 0", format_number(value));
  }
}

void check_velocity(const Eigen::VectorXcd& v, int faces) {
  if (v.size() != faces) {
    throw InputError("normal_velocity", "expected " + std::to_string(faces) +
                                            " values (one per face), got " +
                                            std::to_string(v.size()));
  }
  for (Eigen::Index j = 0; j < v.size(); ++j) {
    if (!(std::isfinite(v[j].real()) && std::isfinite(v[j].imag()))) {
      throw InputError("normal_velocity", "value " + std::to_string(j) + " is not finite",
                       format_number(v[j].real()) + (v[j].imag() < 0 ? "" : "+") +
                           format_number(v[j].imag()) + "j");
    }
  }
}

void check_pressure(const Eigen::VectorXcd& p, int faces) {
  if (p.size() != faces) {
    throw InputError("surface_pressure", "expected " + std::to_string(faces) +
                                             " values (one per face), got " +
                                             std::to_string(p.size()));
  }
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

BemFormulation parse_bem_formulation(const std::string& name) {
  if (name == "conventional") return BemFormulation::kConventional;
  if (name == "burton-miller") return BemFormulation::kBurtonMiller;
  throw InputError("formulation", "must be 'conventional' or 'burton-miller'", "'" + name + "'");
}

double sound_power_level_db(double power_w) {
  if (power_w <= 0.0) return -std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(power_w / 1e-12);
}

struct RadiationSolver::Impl {
  std::vector<Panel> panels;
  std::vector<PreparedPanel> sources;  // the panels prepared for integration
  std::vector<PreparedPanel> images;   // their mirror images (rigid plane only)
  RadiationOptions options;
  double frequency_hz = 0.0;
  double k = 0.0;
  Complex beta{0.0, 0.0};         // Burton-Miller coupling i/k (0 for the CBIE)
  Eigen::MatrixXcd rhs_operator;  // q -> right-hand side (m x m)
  std::unique_ptr<DenseLu> lu;    // factors of the system matrix (m x m)
  RadiationTimings timings;

  // Kernel integrals over source panel j seen from collocation panel i, image included.
  KernelIntegrals row_entry(int i, int j, KernelSet set) const {
    const Panel& pi = panels[i];
    KernelIntegrals s = (i == j) ? acoustics_detail::self_integrals(pi, k)
                                 : acoustics_detail::regular_integrals(sources[j], pi.centroid_m,
                                                                       pi.normal, k, set);
    if (!images.empty()) {
      s += acoustics_detail::regular_integrals(images[j], pi.centroid_m, pi.normal, k, set);
    }
    return s;
  }
};

RadiationSolver::RadiationSolver(const SurfaceMesh& mesh, double frequency_hz,
                                 const RadiationOptions& options)
    : impl_(std::make_unique<Impl>()) {
  // Input, once.
  require_positive("frequency_hz", frequency_hz);
  require_positive("density_kg_per_m3", options.density_kg_per_m3);
  if (options.threads < 0) {
    throw InputError("threads", "must be >= 0 (0: all cores)", std::to_string(options.threads));
  }
  require_positive("sound_speed_m_per_s", options.sound_speed_m_per_s);
  Impl& s = *impl_;
  s.panels = make_panels(mesh);
  if (options.rigid_plane_z_m) {
    const double z0 = *options.rigid_plane_z_m;
    if (!std::isfinite(z0)) {
      throw InputError("rigid_plane_z_m", "must be finite", format_number(z0));
    }
    for (Eigen::Index v = 0; v < mesh.vertices_m.rows(); ++v) {
      if (!(mesh.vertices_m(v, 2) > z0)) {
        throw InputError("rigid_plane_z_m",
                         "the mesh must lie above the plane z = " + format_number(z0) +
                             " m; vertex " + std::to_string(v) +
                             " has z = " + format_number(mesh.vertices_m(v, 2)) + " m");
      }
    }
  }
  s.options = options;
  s.frequency_hz = frequency_hz;
  s.k = 2.0 * kPi * frequency_hz / options.sound_speed_m_per_s;
  const bool burton_miller = options.formulation == BemFormulation::kBurtonMiller;
  s.beta = burton_miller ? Complex(0.0, 1.0 / s.k) : Complex(0.0, 0.0);
  const KernelSet set = burton_miller ? KernelSet::kAll : KernelSet::kSingleDouble;

  const int m = static_cast<int>(s.panels.size());
  s.sources.reserve(m);
  for (const Panel& p : s.panels) s.sources.push_back(acoustics_detail::prepare_panel(p));
  if (options.rigid_plane_z_m) {
    s.images.reserve(m);
    for (const Panel& p : s.panels) {
      s.images.push_back(
          acoustics_detail::prepare_panel(mirror_panel(p, *options.rigid_plane_z_m)));
    }
  }

  // Assembly, in parallel over rows (collocation points); each entry written by one thread.
  //   system:  A = I/2 - K + beta D
  //   rhs:     B = -S + beta (I/2 + K'),  so that A p = B q with q = dp/dn = i omega rho0 v.
  // K' is taken as the adjoint of the collocated K in the area-weighted inner product,
  // K'_ij = K_ji A_j / A_i (what a Galerkin discretisation gives: <psi_i, K' psi_j> =
  // <K psi_i, psi_j>). Collocated directly at the centroids of flat faces, K' misses the
  // curvature of the true surface to first order in the face size (for a sphere of 320
  // faces, K'[1] = -0.468 instead of -1/2), an error the coupling i/k multiplies and that
  // lands on the small radiating part of the pressure at low ka (pulsating sphere,
  // ka = 0.5: -22 % in power). The adjoint form keeps the exact identity
  // sum_i A_i (I/2 + K')_ij = A_j (1/2 + K[1](x_j)) = 0 of the static kernel.
  const auto start = std::chrono::steady_clock::now();
  Eigen::MatrixXcd system(m, m);
  s.rhs_operator.resize(m, m);
  Eigen::MatrixXcd double_layer;  // K (m x m), kept for the adjoint (Burton-Miller only)
  if (burton_miller) double_layer.resize(m, m);
  // Rows in blocks of kBlock, source faces outer within a block: the writes to the
  // column-major matrices stay contiguous and each source face stays in cache.
  constexpr int kBlock = 16;
  const int blocks = (m + kBlock - 1) / kBlock;
  const int team = s.options.threads > 0 ? s.options.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(team)
  for (int b = 0; b < blocks; ++b) {
    const int i_end = std::min(m, (b + 1) * kBlock);
    for (int j = 0; j < m; ++j) {
      for (int i = b * kBlock; i < i_end; ++i) {
        const KernelIntegrals e = s.row_entry(i, j, set);
        const double half = (i == j) ? 0.5 : 0.0;
        system(i, j) = half - e.dlp + s.beta * e.hyper;
        s.rhs_operator(i, j) = -e.single + s.beta * half;
        if (burton_miller) double_layer(i, j) = e.dlp;
      }
    }
  }
  if (burton_miller) {
    // B += beta A^{-1} K^T A, tile by tile (kBlock x kBlock) to keep the transposed reads
    // in cache.
#pragma omp parallel for schedule(dynamic, 1) num_threads(team)
    for (int bj = 0; bj < blocks; ++bj) {
      const int j_end = std::min(m, (bj + 1) * kBlock);
      for (int bi = 0; bi < blocks; ++bi) {
        const int i_end = std::min(m, (bi + 1) * kBlock);
        for (int j = bj * kBlock; j < j_end; ++j) {
          for (int i = bi * kBlock; i < i_end; ++i) {
            s.rhs_operator(i, j) +=
                s.beta * double_layer(j, i) * (s.panels[j].area_m2 / s.panels[i].area_m2);
          }
        }
      }
    }
  }
  s.timings.assembly_s = seconds_since(start);

  // Factorisation, kept for every later solve.
  const auto start_lu = std::chrono::steady_clock::now();
  s.lu = std::make_unique<DenseLu>(std::move(system), s.options.threads);
  s.timings.factorisation_s = seconds_since(start_lu);
}

RadiationSolver::~RadiationSolver() = default;
RadiationSolver::RadiationSolver(RadiationSolver&&) noexcept = default;
RadiationSolver& RadiationSolver::operator=(RadiationSolver&&) noexcept = default;

int RadiationSolver::face_count() const { return static_cast<int>(impl_->panels.size()); }
const std::vector<Panel>& RadiationSolver::panels() const { return impl_->panels; }
double RadiationSolver::frequency_hz() const { return impl_->frequency_hz; }
double RadiationSolver::wavenumber_per_m() const { return impl_->k; }
const RadiationTimings& RadiationSolver::timings() const { return impl_->timings; }

Eigen::VectorXcd RadiationSolver::surface_pressure(
    const Eigen::VectorXcd& normal_velocity_m_per_s) const {
  const Impl& s = *impl_;
  check_velocity(normal_velocity_m_per_s, face_count());
  const double omega = 2.0 * kPi * s.frequency_hz;
  const Eigen::VectorXcd q =
      Complex(0.0, omega * s.options.density_kg_per_m3) * normal_velocity_m_per_s;
  return s.lu->solve(DenseLu::multiply(s.rhs_operator, q));
}

double RadiationSolver::power_w(const Eigen::VectorXcd& normal_velocity_m_per_s,
                                const Eigen::VectorXcd& surface_pressure_pa) const {
  const Eigen::VectorXi one_group = Eigen::VectorXi::Zero(face_count());
  return group_power_w(normal_velocity_m_per_s, surface_pressure_pa, one_group)[0];
}

Eigen::VectorXd RadiationSolver::group_power_w(const Eigen::VectorXcd& normal_velocity_m_per_s,
                                               const Eigen::VectorXcd& surface_pressure_pa,
                                               const Eigen::VectorXi& group_of_face) const {
  const int m = face_count();
  check_velocity(normal_velocity_m_per_s, m);
  check_pressure(surface_pressure_pa, m);
  if (group_of_face.size() != m) {
    throw InputError("groups", "expected " + std::to_string(m) + " labels (one per face), got " +
                                   std::to_string(group_of_face.size()));
  }
  if (m > 0 && group_of_face.minCoeff() < 0) {
    throw InputError("groups", "labels must be >= 0", std::to_string(group_of_face.minCoeff()));
  }
  // Ordered sums, face by face: the same input gives the same bits.
  Eigen::VectorXd power = Eigen::VectorXd::Zero(m > 0 ? group_of_face.maxCoeff() + 1 : 0);
  for (int j = 0; j < m; ++j) {
    power[group_of_face[j]] +=
        0.5 * (surface_pressure_pa[j] * std::conj(normal_velocity_m_per_s[j])).real() *
        impl_->panels[j].area_m2;
  }
  return power;
}

Eigen::VectorXcd RadiationSolver::field_pressure(
    const Eigen::MatrixXd& points_m, const Eigen::VectorXcd& normal_velocity_m_per_s,
    const Eigen::VectorXcd& surface_pressure_pa) const {
  return field_pressures(points_m, normal_velocity_m_per_s, surface_pressure_pa).col(0);
}

Eigen::MatrixXcd RadiationSolver::field_pressures(
    const Eigen::MatrixXd& points_m, const Eigen::MatrixXcd& normal_velocities_m_per_s,
    const Eigen::MatrixXcd& surface_pressures_pa) const {
  const Impl& s = *impl_;
  const int m = face_count();
  if (normal_velocities_m_per_s.cols() != surface_pressures_pa.cols()) {
    throw InputError("surface_pressure",
                     "expected one field per velocity field (" +
                         std::to_string(normal_velocities_m_per_s.cols()) + ")",
                     std::to_string(surface_pressures_pa.cols()));
  }
  for (Eigen::Index c = 0; c < normal_velocities_m_per_s.cols(); ++c) {
    check_velocity(normal_velocities_m_per_s.col(c), m);
    check_pressure(surface_pressures_pa.col(c), m);
  }
  if (points_m.cols() != 3) {
    throw InputError(
        "points", "expected shape (k, 3)",
        "(" + std::to_string(points_m.rows()) + ", " + std::to_string(points_m.cols()) + ")");
  }
  for (Eigen::Index r = 0; r < points_m.rows(); ++r) {
    if (!points_m.row(r).allFinite()) {
      throw InputError("points", "row " + std::to_string(r) + " is not finite");
    }
    if (s.options.rigid_plane_z_m && !(points_m(r, 2) >= *s.options.rigid_plane_z_m)) {
      throw InputError("points",
                       "point " + std::to_string(r) + " lies below the rigid plane z = " +
                           format_number(*s.options.rigid_plane_z_m) + " m",
                       "z = " + format_number(points_m(r, 2)) + " m");
    }
  }
  const double omega = 2.0 * kPi * s.frequency_hz;
  const Eigen::MatrixXcd q =
      Complex(0.0, omega * s.options.density_kg_per_m3) * normal_velocities_m_per_s;
  const int n_points = static_cast<int>(points_m.rows());
  const int fields = static_cast<int>(q.cols());
  Eigen::MatrixXcd p(n_points, fields);
  const Eigen::Vector3d no_normal = Eigen::Vector3d::Zero();
  // p(x) = sum_j [p_j int dG/dn_y - q_j int G], one point per thread, faces in order.
#pragma omp parallel for schedule(dynamic, 4)
  for (int r = 0; r < n_points; ++r) {
    const Eigen::Vector3d x = points_m.row(r).transpose();
    Eigen::VectorXcd sum = Eigen::VectorXcd::Zero(fields);
    for (int j = 0; j < m; ++j) {
      KernelIntegrals e = acoustics_detail::regular_integrals(s.sources[j], x, no_normal, s.k,
                                                              KernelSet::kSingleDouble);
      if (!s.images.empty()) {
        e += acoustics_detail::regular_integrals(s.images[j], x, no_normal, s.k,
                                                 KernelSet::kSingleDouble);
      }
      for (int c = 0; c < fields; ++c) {
        sum[c] += surface_pressures_pa(j, c) * e.dlp - q(j, c) * e.single;
      }
    }
    p.row(r) = sum.transpose();
  }
  return p;
}

}  // namespace beltcore
