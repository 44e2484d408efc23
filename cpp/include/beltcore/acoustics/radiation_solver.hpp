#pragma once
/// Sound radiation of a vibrating closed surface by the boundary element method:
/// constant-element collocation for the exterior Helmholtz problem with a prescribed
/// normal velocity (Neumann), optionally above a rigid plane (image method).
///
/// Time convention e^{-i omega t}: outgoing waves are e^{ikr}, the free-space Green's
/// function is G(x, y) = e^{ik|x-y|} / (4 pi |x-y|), and Euler's equation gives
/// dp/dn = i omega rho0 v_n on the surface (n pointing into the fluid). Complex
/// amplitudes are peak values: the time signal is Re(p e^{-i omega t}).
///
/// Boundary integral equations (n into the fluid, x on a flat element so c(x) = 1/2;
/// Colton and Kress, "Integral Equation Methods in Scattering Theory", 1983, ch. 3):
///   conventional (CBIE):  p/2 - K p = -S q,
///   hypersingular (HBIE): D p = q/2 + K' q,
/// with q = dp/dn, S q = int G q, K p = int dG/dn_y p, K' q = int dG/dn_x q and
/// D p = f.p. int d2G/dn_x dn_y p. Burton and Miller (Proc. R. Soc. A 323, 1971) add
/// beta times the HBIE to the CBIE; with beta = i/k the sum has a unique solution at every
/// real wavenumber, including the irregular frequencies where the CBIE alone fails (for a
/// sphere of radius a, j_n(ka) = 0: ka = pi, 4.49, ...).

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "beltcore/acoustics/surface_mesh.hpp"

namespace beltcore {

/// Which boundary integral equation the solver discretises.
enum class BemFormulation {
  kConventional,  ///< CBIE alone: cheaper, wrong near the irregular frequencies.
  kBurtonMiller,  ///< CBIE + (i/k) HBIE: correct at every frequency.
};

/// "conventional" or "burton-miller"; throws InputError("formulation", ...) otherwise.
BemFormulation parse_bem_formulation(const std::string& name);

/// The fluid and the surroundings of the radiating surface.
struct RadiationOptions {
  /// Fluid density rho0, kg/m^3 (> 0).
  double density_kg_per_m3 = 1.21;
  /// Speed of sound c, m/s (> 0).
  double sound_speed_m_per_s = 343.0;
  BemFormulation formulation = BemFormulation::kBurtonMiller;
  /// Height z0 of an infinite rigid plane z = z0, m; the mesh must lie in z > z0.
  /// Empty: free space.
  std::optional<double> rigid_plane_z_m;
  /// Threads of the assembly and the factorisation (>= 0); 0: OpenMP's and OpenBLAS's
  /// own choice (all cores). The pipeline gives the boundary elements it assembles during
  /// the time march the cores the march leaves. With OpenBLAS its thread count is
  /// process-wide: it is set for the factorisation and restored after, so no other
  /// factorisation through BLAS should run at the same time.
  int threads = 0;
};

/// Wall times of the solver's construction, s.
struct RadiationTimings {
  double assembly_s = 0.0;
  double factorisation_s = 0.0;
};

/// The boundary element system of one mesh at one frequency, assembled and factorised
/// once; each solve() for a new velocity field then costs two dense matrix-vector
/// products and a triangular solve.
///
/// Discretisation: one unknown (the pressure) per face, collocation at the face centroid.
/// Integrals over the collocation point's own face are done in polar coordinates about
/// the point, exactly in the radius (S and the hypersingular D in Hadamard's finite part;
/// K and K' vanish on a flat face); other faces by Gauss rules on triangles, with
/// adaptive subdivision when a face is closer than twice its size (thin bodies, faces
/// near their image in the rigid plane). Assembly runs in parallel over rows (OpenMP);
/// each entry is computed by one thread, so the result does not depend on the number of
/// threads. The factorisation is a dense LU with partial pivoting. K' is taken as the
/// area-weighted adjoint of the collocated K (K'_ij = K_ji A_j / A_i, as a Galerkin scheme
/// has it), which keeps Burton-Miller accurate at low ka on faceted curved surfaces.
///
/// Accuracy: O(h^2) in the face size h on smooth surfaces (pulsating sphere, ka = 1: 0.92 %
/// at 980 faces, 0.45 % at 2,000). At low frequency Burton-Miller is sensitive to faces of
/// different sizes meeting across a sharp fold (a thin strip's long edges): keep them alike.
class RadiationSolver {
 public:
  /// Checks the input, assembles and factorises.
  /// mesh: a closed surface (see make_panels), m. frequency_hz: > 0, Hz.
  /// Throws InputError for bad input (mesh, frequency_hz, options, rigid_plane_z_m).
  RadiationSolver(const SurfaceMesh& mesh, double frequency_hz,
                  const RadiationOptions& options = {});
  ~RadiationSolver();
  RadiationSolver(RadiationSolver&&) noexcept;
  RadiationSolver& operator=(RadiationSolver&&) noexcept;

  /// Number of faces (unknowns).
  int face_count() const;
  /// The checked faces, in mesh order.
  const std::vector<Panel>& panels() const;
  /// Frequency, Hz.
  double frequency_hz() const;
  /// Wavenumber k = 2 pi f / c, 1/m.
  double wavenumber_per_m() const;
  const RadiationTimings& timings() const;

  /// Surface pressure (one complex amplitude per face), Pa, for the normal velocity
  /// normal_velocity_m_per_s (one complex amplitude per face, m/s, positive out of the
  /// body). Throws InputError for a wrong length or a value that is not finite.
  Eigen::VectorXcd surface_pressure(const Eigen::VectorXcd& normal_velocity_m_per_s) const;

  /// Radiated sound power W = 1/2 Re sum_j p_j conj(v_j) A_j, W, from a velocity field and
  /// the surface pressure solve() gave for it.
  double power_w(const Eigen::VectorXcd& normal_velocity_m_per_s,
                 const Eigen::VectorXcd& surface_pressure_pa) const;

  /// Power through the faces of each group, W: entry g sums 1/2 Re p_j conj(v_j) A_j over
  /// the faces j with group_of_face[j] == g. group_of_face: one label >= 0 per face. The
  /// entries add up to power_w(). Throws InputError("groups", ...) for bad labels.
  Eigen::VectorXd group_power_w(const Eigen::VectorXcd& normal_velocity_m_per_s,
                                const Eigen::VectorXcd& surface_pressure_pa,
                                const Eigen::VectorXi& group_of_face) const;

  /// Pressure at field points (k x 3, m, in the fluid), Pa, by the Kirchhoff-Helmholtz
  /// representation p(x) = sum_j [p_j int dG/dn_y - q_j int G] over the faces (G with its
  /// image term when there is a rigid plane). Throws InputError("points", ...) for a wrong
  /// shape, a value that is not finite or a point below the rigid plane.
  Eigen::VectorXcd field_pressure(const Eigen::MatrixXd& points_m,
                                  const Eigen::VectorXcd& normal_velocity_m_per_s,
                                  const Eigen::VectorXcd& surface_pressure_pa) const;
  /// The same for several fields at once, one per column of the velocities and of their
  /// surface pressures (m x c): k x c, each column as field_pressure would give it. The
  /// kernels are integrated once per point and face for all the fields.
  Eigen::MatrixXcd field_pressures(const Eigen::MatrixXd& points_m,
                                   const Eigen::MatrixXcd& normal_velocities_m_per_s,
                                   const Eigen::MatrixXcd& surface_pressures_pa) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Sound power level L_W = 10 log10(W / 1e-12 W), dB; -inf for zero power.
double sound_power_level_db(double power_w);

}  // namespace beltcore
