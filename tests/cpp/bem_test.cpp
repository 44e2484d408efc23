// Boundary element acoustics (beltcore_acoustics): closed-form verification of the
// radiation solver and checks of the mesh rules.
//
// Closed forms, time convention e^{-i omega t} (Pierce, "Acoustics", 1989, sec. 4-3 to 4-5;
// Morse and Ingard, "Theoretical Acoustics", 1968, sec. 7.2):
//  - pulsating sphere, radius a, v_n = U: p = A h0(kr), so at r = a
//      p = rho0 c U (ika) / (ika - 1),  W = 2 pi a^2 rho0 c U^2 (ka)^2 / (1 + (ka)^2);
//  - oscillating sphere, v_n = U cos(theta): p = B h1(kr) cos(theta) with
//    h1(x) = -e^{ix} (x + i) / x^2, so the specific impedance at r = a is
//      z = p / v_n = i rho0 c h1(ka) / h1'(ka),
//      Re z = rho0 c (ka)^4 / (4 + (ka)^4),
//    and W = 1/2 Re z U^2 int cos^2 dS = (2 pi / 3) rho0 c U^2 a^2 (ka)^4 / (4 + (ka)^4);
//  - a monopole at height h above a rigid plane radiates, with its image,
//      W / W0 = 1 + sin(2kh) / (2kh).
//
// Mesh sizes: the error of constant elements on a faceted sphere falls as h^2 (measured:
// pulsating sphere at ka = 1, 0.92 % at 980 faces, 0.45 % at 2,000); the sphere tests use
// 2,000 faces (1 % goal), the plane tests 500 faces of a small sphere (the ratio W/W0 of
// two solves on the same mesh, where most of the discretisation error cancels).

#include <gtest/gtest.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>

#include "beltcore/acoustics/mesh_shapes.hpp"
#include "beltcore/acoustics/radiation_solver.hpp"
#include "beltcore/common/error.hpp"

namespace beltcore {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRho = 1.21;
constexpr double kC = 343.0;
constexpr double kU = 1e-3;  // velocity amplitude, m/s

double pulsating_power_w(double a, double ka) {
  return 2.0 * kPi * a * a * kRho * kC * kU * kU * ka * ka / (1.0 + ka * ka);
}

double oscillating_power_w(double a, double ka) {
  const double ka4 = std::pow(ka, 4);
  return 2.0 * kPi / 3.0 * kRho * kC * kU * kU * a * a * ka4 / (4.0 + ka4);
}

RadiationOptions options_for(BemFormulation formulation) {
  RadiationOptions o;
  o.density_kg_per_m3 = kRho;
  o.sound_speed_m_per_s = kC;
  o.formulation = formulation;
  return o;
}

double frequency_for(double ka, double a) { return ka * kC / (2.0 * kPi * a); }

Eigen::VectorXcd uniform_velocity(const RadiationSolver& s) {
  return Eigen::VectorXcd::Constant(s.face_count(), kU);
}

// v_n = U cos(theta), theta the polar angle of each face centroid.
Eigen::VectorXcd oscillating_velocity(const RadiationSolver& s, Eigen::Vector3d centre) {
  Eigen::VectorXcd v(s.face_count());
  for (int j = 0; j < s.face_count(); ++j) {
    const Eigen::Vector3d c = s.panels()[j].centroid_m - centre;
    v[j] = kU * c.z() / c.norm();
  }
  return v;
}

double power_of(const RadiationSolver& s, const Eigen::VectorXcd& v) {
  return s.power_w(v, s.surface_pressure(v));
}

SurfaceMesh translated(SurfaceMesh mesh, const Eigen::Vector3d& offset) {
  mesh.vertices_m.rowwise() += offset.transpose();
  return mesh;
}

class SphereTest : public ::testing::Test {
 protected:
  static constexpr double kRadius = 0.1;
  static void SetUpTestSuite() { mesh_ = new SurfaceMesh(sphere_mesh(kRadius, 10)); }
  static void TearDownTestSuite() { delete mesh_; }
  static SurfaceMesh* mesh_;
};
SurfaceMesh* SphereTest::mesh_ = nullptr;

// 1. Pulsating sphere, 2,000 faces: Burton-Miller within 1 % at ka = 0.5, 2 and pi (the
// first irregular frequency of the CBIE, j0(ka) = 0), where the CBIE alone is off by more
// than 5 % while it is within 1 % at ka = 2.
TEST_F(SphereTest, PulsatingSpherePowerBurtonMiller) {
  ASSERT_EQ(mesh_->faces.rows(), 2000);
  std::printf("pulsating sphere, 2000 faces\n  formulation    ka      error %%\n");
  for (double ka : {0.5, 2.0, kPi}) {
    RadiationSolver solver(*mesh_, frequency_for(ka, kRadius),
                           options_for(BemFormulation::kBurtonMiller));
    const double error =
        power_of(solver, uniform_velocity(solver)) / pulsating_power_w(kRadius, ka) - 1.0;
    std::printf("  burton-miller  %.4f  %+.3f\n", ka, 100.0 * error);
    EXPECT_LT(std::abs(error), 0.01) << "ka = " << ka;
  }
}

TEST_F(SphereTest, PulsatingSphereConventionalSpikesAtPi) {
  RadiationSolver regular(*mesh_, frequency_for(2.0, kRadius),
                          options_for(BemFormulation::kConventional));
  const double error_regular =
      power_of(regular, uniform_velocity(regular)) / pulsating_power_w(kRadius, 2.0) - 1.0;
  RadiationSolver irregular(*mesh_, frequency_for(kPi, kRadius),
                            options_for(BemFormulation::kConventional));
  const double error_irregular =
      power_of(irregular, uniform_velocity(irregular)) / pulsating_power_w(kRadius, kPi) - 1.0;
  std::printf("  conventional   2.0000  %+.3f\n  conventional   %.4f  %+.3f\n",
              100.0 * error_regular, kPi, 100.0 * error_irregular);
  EXPECT_LT(std::abs(error_regular), 0.01);
  EXPECT_GT(std::abs(error_irregular), 0.05);
}

// 2. Oscillating sphere, v_n = U cos(theta), 2,000 faces: within 1 % at ka = 1 and at the
// first irregular frequency of the dipole mode (j1'(ka)... j1(ka) = 0, ka = 4.4934), where
// the CBIE is off by more than 5 %.
TEST_F(SphereTest, OscillatingSpherePower) {
  std::printf("oscillating sphere, 2000 faces\n  formulation    ka      error %%\n");
  for (double ka : {1.0, 4.4934094579}) {
    RadiationSolver solver(*mesh_, frequency_for(ka, kRadius),
                           options_for(BemFormulation::kBurtonMiller));
    const double error = power_of(solver, oscillating_velocity(solver, Eigen::Vector3d::Zero())) /
                             oscillating_power_w(kRadius, ka) -
                         1.0;
    std::printf("  burton-miller  %.4f  %+.3f\n", ka, 100.0 * error);
    EXPECT_LT(std::abs(error), 0.01) << "ka = " << ka;
  }
  RadiationSolver conventional(*mesh_, frequency_for(4.4934094579, kRadius),
                               options_for(BemFormulation::kConventional));
  const double error =
      power_of(conventional, oscillating_velocity(conventional, Eigen::Vector3d::Zero())) /
          oscillating_power_w(kRadius, 4.4934094579) -
      1.0;
  std::printf("  conventional   4.4934  %+.3f\n", 100.0 * error);
  EXPECT_GT(std::abs(error), 0.05);
}

// Field pressure of the pulsating sphere at r = 2a and 5a against
// p(r) = rho0 c U (a/r) (ika) / (ika - 1) e^{ik(r - a)}, within 1 % in magnitude and 0.01 rad.
TEST_F(SphereTest, PulsatingSphereFieldPressure) {
  const double ka = 1.0;
  RadiationSolver solver(*mesh_, frequency_for(ka, kRadius),
                         options_for(BemFormulation::kBurtonMiller));
  const Eigen::VectorXcd v = uniform_velocity(solver);
  const Eigen::VectorXcd p = solver.surface_pressure(v);
  Eigen::MatrixXd points(3, 3);
  points << 2 * kRadius, 0, 0, 0, -5 * kRadius, 0, 0.3 * kRadius, 0.4 * kRadius, -3 * kRadius;
  const Eigen::VectorXcd field = solver.field_pressure(points, v, p);
  const double k = solver.wavenumber_per_m();
  const std::complex<double> ika(0.0, ka);
  for (int r = 0; r < points.rows(); ++r) {
    const double dist = points.row(r).norm();
    const std::complex<double> exact = kRho * kC * kU * (kRadius / dist) * ika / (ika - 1.0) *
                                       std::exp(std::complex<double>(0.0, k * (dist - kRadius)));
    EXPECT_NEAR(std::abs(field[r]) / std::abs(exact), 1.0, 0.01) << "point " << r;
    EXPECT_NEAR(std::arg(field[r] / exact), 0.0, 0.01) << "point " << r;
  }
}

// 3. A small pulsating sphere (radius 10 mm, ka = 0.1 at 540 Hz) above a rigid plane:
// power ratio to free space against 1 + sin(2kh)/(2kh) at h = 0.1 m (1.464) and h = 12 mm
// (2 mm gap: nearly singular image integrals; 1.991), within 1 %.
TEST(RigidPlaneTest, MonopoleAbovePlaneAgainstImageSource) {
  const double a = 0.01;
  const double f = 540.0;
  const SurfaceMesh sphere = sphere_mesh(a, 5);
  RadiationSolver free_space(sphere, f, options_for(BemFormulation::kBurtonMiller));
  const double w0 = power_of(free_space, uniform_velocity(free_space));
  const double k = free_space.wavenumber_per_m();
  std::printf("monopole above a rigid plane, %d faces, 540 Hz\n  h_m     W/W0     closed form\n",
              free_space.face_count());
  for (double h : {0.1, 0.03, 0.012}) {
    RadiationOptions o = options_for(BemFormulation::kBurtonMiller);
    o.rigid_plane_z_m = -0.2;
    RadiationSolver solver(translated(sphere, {0.0, 0.0, -0.2 + h}), f, o);
    const double ratio = power_of(solver, uniform_velocity(solver)) / w0;
    const double exact = 1.0 + std::sin(2 * k * h) / (2 * k * h);
    std::printf("  %.3f   %.4f   %.4f\n", h, ratio, exact);
    EXPECT_NEAR(ratio / exact, 1.0, 0.01) << "h = " << h;
  }
  EXPECT_NEAR(1.0 + std::sin(2 * k * 0.1) / (2 * k * 0.1), 1.464, 0.0005);
}

// The image method against the same problem done the long way: the body and its mirror
// image in free space, moving symmetrically, radiate twice the power of the body above
// the plane, with the same surface pressure (a thin strip 1 mm above the plane).
TEST(RigidPlaneTest, ImageMethodEqualsMirroredPairInFreeSpace) {
  const BoxMesh strip = box_mesh(0.2, 0.025, 0.005, 16, 2, 1);
  const double gap = 0.001;
  SurfaceMesh above = translated(strip.mesh, {0.0, 0.0, 0.0025 + gap});
  // The pair: the strip and its mirror image (z -> -z, faces reversed to stay outward).
  const Eigen::Index nv = above.vertices_m.rows();
  const Eigen::Index nf = above.faces.rows();
  SurfaceMesh pair;
  pair.vertices_m.resize(2 * nv, 3);
  pair.vertices_m.topRows(nv) = above.vertices_m;
  pair.vertices_m.bottomRows(nv) = above.vertices_m;
  pair.vertices_m.bottomRows(nv).col(2) *= -1.0;
  pair.faces.resize(2 * nf, 4);
  pair.faces.topRows(nf) = above.faces;
  // Reversed as (0, 3, 2, 1): the same first corner, so the same diagonal splits the quad.
  for (Eigen::Index f = 0; f < nf; ++f) {
    pair.faces.row(nf + f) << above.faces(f, 0), above.faces(f, 3), above.faces(f, 2),
        above.faces(f, 1);
  }
  pair.faces.bottomRows(nf).array() += static_cast<int>(nv);
  RadiationOptions o = options_for(BemFormulation::kBurtonMiller);
  o.rigid_plane_z_m = 0.0;
  const double f = 540.0;
  RadiationSolver half_space(above, f, o);
  RadiationSolver free_pair(pair, f, options_for(BemFormulation::kBurtonMiller));
  Eigen::VectorXcd v(nf);
  for (Eigen::Index j = 0; j < nf; ++j) v[j] = kU * half_space.panels()[j].normal.z();
  Eigen::VectorXcd v_pair(2 * nf);
  v_pair << v, v;
  const Eigen::VectorXcd p = half_space.surface_pressure(v);
  const Eigen::VectorXcd p_pair = free_pair.surface_pressure(v_pair);
  EXPECT_LT((p - p_pair.head(nf)).norm(), 1e-9 * p.norm());
  EXPECT_NEAR(free_pair.power_w(v_pair, p_pair) / half_space.power_w(v, p), 2.0, 1e-9);
}

// 4. Thin strip 200 x 25 x 5 mm in rigid translation along z with a half-sine profile
// along its length (top faces +U sin(pi s / L), bottom faces -U sin(pi s / L), edges at
// rest), 540 Hz: the power converges under refinement, successive meshes within 0.3 dB
// and the differences shrinking. The meshes keep the faces on both sides of the long
// folds the same size (width / n_width = thickness / n_thickness): Burton-Miller on
// constant elements is sensitive to a size mismatch there (README, Acoustics). 250, 1,000
// and 2,250 faces here; benchmarks/bench_bem.py adds 4,000.
TEST(StripTest, PowerConvergesUnderRefinement) {
  struct Level {
    int nl, nw, nt;
  };
  const Level levels[] = {{20, 5, 1}, {40, 10, 2}, {60, 15, 3}};
  std::printf(
      "strip 200 x 25 x 5 mm, 540 Hz, U = 1 mm/s\n"
      "  faces  formulation    W (W)        L_W (dB)   change (dB)  assembly (s)\n");
  double previous_db = 0.0;
  double previous_change = 1e9;
  for (const Level& l : levels) {
    const BoxMesh strip = box_mesh(0.2, 0.025, 0.005, l.nl, l.nw, l.nt);
    RadiationSolver solver(strip.mesh, 540.0, options_for(BemFormulation::kBurtonMiller));
    Eigen::VectorXcd v = Eigen::VectorXcd::Zero(solver.face_count());
    for (int j = 0; j < solver.face_count(); ++j) {
      const double s = solver.panels()[j].centroid_m.x() + 0.1;
      const double profile = kU * std::sin(kPi * s / 0.2);
      if (strip.group[j] == kBoxTop) v[j] = profile;
      if (strip.group[j] == kBoxBottom) v[j] = -profile;
    }
    const double w = power_of(solver, v);
    const double db = sound_power_level_db(w);
    const double change = &l == levels ? 0.0 : db - previous_db;
    std::printf("  %5d  burton-miller  %.5e  %9.4f  %+10.4f  %8.2f\n", solver.face_count(), w, db,
                change, solver.timings().assembly_s);
    if (&l != levels) {
      EXPECT_LT(std::abs(change), 0.3) << solver.face_count() << " faces";
      EXPECT_LT(std::abs(change), std::abs(previous_change)) << solver.face_count() << " faces";
      previous_change = change;
    }
    previous_db = db;
  }
}

// Per-group powers add up to the total; the same solve through a second velocity field
// reuses the factorisation (power linear in the superposition).
TEST(RadiationSolverTest, GroupPowersAddUpAndSolvesAreLinear) {
  const BoxMesh strip = box_mesh(0.2, 0.025, 0.005, 16, 2, 1);
  RadiationSolver solver(strip.mesh, 540.0, options_for(BemFormulation::kBurtonMiller));
  Eigen::VectorXcd v1 = Eigen::VectorXcd::Zero(solver.face_count());
  Eigen::VectorXcd v2 = Eigen::VectorXcd::Zero(solver.face_count());
  for (int j = 0; j < solver.face_count(); ++j) {
    if (strip.group[j] == kBoxTop) v1[j] = kU;
    if (strip.group[j] == kBoxBottom) v2[j] = std::complex<double>(0.0, kU);
  }
  const Eigen::VectorXcd p1 = solver.surface_pressure(v1);
  const Eigen::VectorXcd p2 = solver.surface_pressure(v2);
  const Eigen::VectorXcd p12 = solver.surface_pressure(v1 + v2);
  EXPECT_LT((p12 - p1 - p2).norm(), 1e-12 * p12.norm());
  const Eigen::VectorXd groups = solver.group_power_w(v1 + v2, p12, strip.group);
  ASSERT_EQ(groups.size(), 3);
  EXPECT_NEAR(groups.sum(), solver.power_w(v1 + v2, p12), 1e-15);
  EXPECT_EQ(groups[kBoxEdge], 0.0);  // edges at rest
}

// The same input gives the same bits with one thread or two.
TEST(RadiationSolverTest, DeterministicAcrossThreadCounts) {
  const SurfaceMesh sphere = sphere_mesh(0.1, 4);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  RadiationSolver one(sphere, 500.0, options_for(BemFormulation::kBurtonMiller));
  omp_set_num_threads(2);
  RadiationSolver two(sphere, 500.0, options_for(BemFormulation::kBurtonMiller));
  omp_set_num_threads(threads);
  const Eigen::VectorXcd v = oscillating_velocity(one, Eigen::Vector3d::Zero());
  const Eigen::VectorXcd p1 = one.surface_pressure(v);
  const Eigen::VectorXcd p2 = two.surface_pressure(v);
  for (int j = 0; j < one.face_count(); ++j) {
    ASSERT_EQ(p1[j], p2[j]) << "face " << j;
  }
}

TEST(SoundPowerLevelTest, ReferenceIsOnePicowatt) {
  EXPECT_DOUBLE_EQ(sound_power_level_db(1e-12), 0.0);
  EXPECT_DOUBLE_EQ(sound_power_level_db(1e-2), 100.0);
  EXPECT_TRUE(std::isinf(sound_power_level_db(0.0)));
}

// Mesh helpers: counts, closure and outward orientation (make_panels checks them).
TEST(MeshShapesTest, SphereAndBoxAreClosedAndOutward) {
  const SurfaceMesh sphere = sphere_mesh(0.5, 3);
  EXPECT_EQ(sphere.faces.rows(), 180);
  EXPECT_EQ(sphere.vertices_m.rows(), 92);
  const std::vector<Panel> panels = make_panels(sphere);
  for (const Panel& p : panels) EXPECT_GT(p.normal.dot(p.centroid_m), 0.0);
  const BoxMesh box = box_mesh(0.2, 0.025, 0.005, 8, 2, 1);
  EXPECT_EQ(box.mesh.faces.rows(), 2 * (16 + 8 + 2));
  double area = 0.0;
  for (const Panel& p : make_panels(box.mesh)) area += p.area_m2;
  EXPECT_NEAR(area, 2 * (0.2 * 0.025 + 0.2 * 0.005 + 0.025 * 0.005), 1e-15);
  const std::vector<Panel> box_panels = make_panels(box.mesh);
  for (int j = 0; j < box.mesh.faces.rows(); ++j) {
    if (box.group[j] == kBoxTop) EXPECT_EQ(box_panels[j].normal.z(), 1.0);
    if (box.group[j] == kBoxBottom) EXPECT_EQ(box_panels[j].normal.z(), -1.0);
    if (box.group[j] == kBoxEdge) EXPECT_EQ(box_panels[j].normal.z(), 0.0);
  }
}

// The mesh rules, each with its message.
std::string error_of(const SurfaceMesh& mesh) {
  try {
    make_panels(mesh);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SurfaceMeshTest, RulesNameTheArgumentAndTheValue) {
  SurfaceMesh tetra;
  tetra.vertices_m.resize(4, 3);
  tetra.vertices_m << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  tetra.faces.resize(4, 3);
  tetra.faces << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  EXPECT_EQ(error_of(tetra), "no error");

  SurfaceMesh m = tetra;
  m.faces(3, 2) = 12;
  EXPECT_EQ(error_of(m), "faces: index 12 out of range for 4 vertices, in face 3");
  m = tetra;
  m.faces(1, 2) = 0;
  EXPECT_EQ(error_of(m), "faces: face 1 repeats vertex 0 (0, 1, 0)");
  m = tetra;
  m.faces.row(0) << 0, 1, 2;
  EXPECT_EQ(error_of(m),
            "faces: edge 0-1 runs the same way in faces 0 and 1: faces must all be "
            "counter-clockwise seen from outside");
  m = tetra;
  m.faces = tetra.faces.rowwise().reverse();
  EXPECT_EQ(error_of(m),
            "faces: the surface encloses a negative volume: faces must be counter-clockwise "
            "seen from outside, not clockwise (got -0.166667 m^3)");
  BoxMesh open = box_mesh(1.0, 1.0, 1.0, 2, 1, 1);
  open.mesh.faces.conservativeResize(open.mesh.faces.rows() - 1, 4);
  EXPECT_EQ(error_of(open.mesh),
            "faces: the surface is not closed: edge 1-4 of face 1 belongs to no other face");
  m = tetra;
  m.vertices_m.row(3) << 0.5, 0.5, 0.0;
  EXPECT_EQ(error_of(m), "faces: face 3 has zero area (vertices 1, 2, 3)");
  m = tetra;
  m.vertices_m(2, 1) = std::nan("");
  EXPECT_EQ(error_of(m), "vertices: row 2 is not finite");
  m = tetra;
  m.vertices_m.conservativeResize(4, 2);
  EXPECT_EQ(error_of(m), "vertices: expected shape (n, 3) with n >= 4 (got (4, 2))");

  // A box with one quadrilateral bent out of its plane.
  BoxMesh box = box_mesh(1.0, 1.0, 1.0, 1, 1, 1);
  box.mesh.vertices_m(box.mesh.faces(0, 0), 2) += 0.1;
  EXPECT_EQ(error_of(box.mesh),
            "faces: quadrilateral 0 is not planar (a corner lies off its plane by 0.0117265 "
            "of its size)");
}

TEST(RadiationSolverTest, RigidPlaneMustLieBelowTheMesh) {
  RadiationOptions o;
  o.rigid_plane_z_m = 0.0;
  try {
    RadiationSolver solver(sphere_mesh(0.1, 1), 100.0, o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "rigid_plane_z_m: the mesh must lie above the plane z = 0 m; vertex 0 has "
                 "z = 0 m");
  }
}

}  // namespace
}  // namespace beltcore
