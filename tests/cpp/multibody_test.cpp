// Planar multibody DAE: Jacobian against finite differences of the residual, and a
// pinned chain of rigid links against its closed-form transverse modes and energy.
#include "beltcore/dynamics/multibody.hpp"
#include "beltcore/dynamics/force_elements.hpp"

#include <gtest/gtest.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "beltcore/integrator/ida_integrator.hpp"

namespace beltcore {
namespace {

// A straight chain of `links` rigid links (length a, mass m, inertia I) along x, its end
// points pinned to ground, joined at their ends by zero-length springs k (cord) with
// bending springs kb between neighbours, pre-tensioned to T.
struct PinnedChain {
  int links = 20;
  double a = 9.525e-3, m = 1.143e-3, inertia = 8.27e-9;
  double k = 4.2e7, c = 0.0, kb = 0.0, cb = 0.0, tension = 300.0;

  double gap() const { return tension / k; }
  double x_center(int j) const { return gap() + (j + 0.5) * a + j * gap(); }

  MultibodySystem build() const {
    std::vector<Body> bodies(links);
    for (int j = 0; j < links; ++j) {
      bodies[j].name = "link" + std::to_string(j);
      bodies[j].mass_kg = m;
      bodies[j].inertia_kg_m2 = inertia;
    }
    std::vector<std::unique_ptr<ForceElement>> elements;
    const Eigen::Vector2d rear(-a / 2, 0.0), front(a / 2, 0.0);
    elements.push_back(std::make_unique<PointSpringDamper>(0, rear, -1, Eigen::Vector2d::Zero(), k,
                                                           c, Eigen::Vector2d(0.0, 0.0)));
    for (int j = 0; j + 1 < links; ++j) {
      elements.push_back(std::make_unique<PointSpringDamper>(j, front, j + 1, rear, k, c));
      if (kb > 0.0 || cb > 0.0) {
        elements.push_back(std::make_unique<RotarySpringDamper>(j, j + 1, kb, cb, 0.0));
      }
    }
    const double end = links * a + (links + 1) * gap();
    elements.push_back(std::make_unique<PointSpringDamper>(
        links - 1, front, -1, Eigen::Vector2d::Zero(), k, c, Eigen::Vector2d(end, 0.0)));
    return MultibodySystem(std::move(bodies), std::move(elements));
  }

  // Closed form for pin-jointed rigid links, transverse mode n (w_j = sin(j kappa)):
  // w^2 = (2T/a)(1 - cos kappa) / (2(m/4 + I/a^2) + 2(m/4 - I/a^2) cos kappa).
  double mode_frequency_hz(int n) const {
    const double kappa = n * M_PI / links;
    const double diag = m / 4 + inertia / (a * a), off = m / 4 - inertia / (a * a);
    const double w2 =
        (2 * tension / a) * (1 - std::cos(kappa)) / (2 * diag + 2 * off * std::cos(kappa));
    return std::sqrt(w2) / (2 * M_PI);
  }

  // State at rest in the straight line with joint velocities v0 sin(j kappa).
  void initial_state(const MultibodySystem& sys, int n, double v0, std::vector<double>& y) const {
    const int dof = sys.free_count();
    y.assign(2 * dof, 0.0);
    const double kappa = n * M_PI / links;
    for (int j = 0; j < links; ++j) {
      y[sys.free_index(j, 0)] = x_center(j);
      const double w_rear = v0 * std::sin(j * kappa), w_front = v0 * std::sin((j + 1) * kappa);
      y[dof + sys.free_index(j, 1)] = 0.5 * (w_rear + w_front);
      y[dof + sys.free_index(j, 2)] = (w_front - w_rear) / a;
    }
  }
};

// The assembled Jacobian equals central finite differences of the residual.
TEST(Multibody, JacobianMatchesFiniteDifferences) {
  PinnedChain chain;
  chain.links = 4;
  chain.c = 3.0;
  chain.kb = 0.1;
  chain.cb = 1e-4;
  MultibodySystem sys = chain.build();
  const int n = sys.size();
  std::vector<double> y, yp(n);
  chain.initial_state(sys, 1, 0.3, y);
  for (int i = 0; i < n; ++i) {
    y[i] += 1e-6 * std::sin(1.7 * i);  // a generic, non-equilibrium state
    yp[i] = 0.2 * std::cos(0.9 * i);
  }
  const double cj = 1234.5;
  std::vector<Eigen::Triplet<double>> triplets;
  sys.jacobian(0.0, cj, y.data(), yp.data(), triplets);
  Eigen::SparseMatrix<double> J(n, n);
  J.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::MatrixXd dense = J;
  std::vector<double> rp(n), rm(n);
  for (int j = 0; j < n; ++j) {
    // Step and tolerance: rounding in the joint stretch (positions ~0.03 m, k = 4.2e7 N/m)
    // puts noise k eps |x| / h ~ 3e-5 on the quotient; truncation is ~1e-6 at h = 1e-5.
    const double h = 1e-5;
    std::vector<double> y1 = y, y2 = y, yp1 = yp, yp2 = yp;
    y1[j] += h;
    y2[j] -= h;
    yp1[j] += cj * h;
    yp2[j] -= cj * h;
    sys.residual(0.0, y1.data(), yp1.data(), rp.data());
    sys.residual(0.0, y2.data(), yp2.data(), rm.data());
    for (int i = 0; i < n; ++i) {
      const double fd = (rp[i] - rm[i]) / (2 * h);
      EXPECT_NEAR(dense(i, j), fd, 1e-4 + 1e-6 * std::abs(fd)) << "entry " << i << "," << j;
    }
  }
}

// Free transverse vibration of the pinned chain in mode n: the period measured from the
// zero crossings of a link's transverse velocity matches the closed form.
class PinnedChainModes : public ::testing::TestWithParam<int> {};

TEST_P(PinnedChainModes, RingAtClosedFormFrequency) {
  const int mode = GetParam();
  PinnedChain chain;
  MultibodySystem sys = chain.build();
  std::vector<double> y;
  chain.initial_state(sys, mode, 1e-3, y);
  const double f = chain.mode_frequency_hz(mode);
  std::vector<double> yp = sys.consistent_derivatives(0.0, y.data());
  const int dof = sys.free_count();
  IntegratorOptions options;
  // BDF of order <= 2 is A-stable: the undamped ~30 kHz joint modes need not be resolved.
  options.relative_tolerance = 1e-5;
  options.absolute_tolerance = 1e-10;
  options.max_order = 2;
  const int probe = dof + sys.free_index(0, 1);  // transverse velocity of link 0
  const double periods = 6.0, dt = 1.0 / (f * 200.0);
  const long samples = static_cast<long>(periods * 200.0);
  std::vector<double> crossings;
  double previous = 0.0, t_previous = 0.0;
  // The straight, tensioned chain stores the static spring energy; the vibration energy
  // is the rest: initially all kinetic.
  const double energy_static = sys.potential_energy(0.0, y.data());
  const double energy0 = sys.kinetic_energy(0.0, y.data());
  double worst_energy_error = 0.0;
  const IntegratorStats stats =
      integrate(sys, 0.0, y, yp, 0.0, dt, samples, options,
                [&](long k, double t, const double* ys, const double*) {
                  const double v = ys[probe];
                  if (k > 0 && previous > 0.0 && v <= 0.0) {
                    crossings.push_back(t_previous + (t - t_previous) * previous / (previous - v));
                  }
                  previous = v;
                  t_previous = t;
                  const double energy =
                      sys.kinetic_energy(t, ys) + sys.potential_energy(t, ys) - energy_static;
                  worst_energy_error = std::max(worst_energy_error, std::abs(energy - energy0));
                });
  RecordProperty("steps", static_cast<int>(stats.steps));
  ASSERT_GE(crossings.size(), 4u);
  const double period = (crossings.back() - crossings.front()) / (crossings.size() - 1);
  // Measured: -5.9e-4, -5.7e-4, -5.6e-4 for modes 1-3 (joint compliance -T/(2 k a) =
  // -3.7e-4, the rest BDF2 phase error at rtol 1e-5).
  EXPECT_NEAR(1.0 / period, f, 1e-3 * f) << "mode " << mode;
  // With damping off the energy (kinetic + spring) is conserved: drift below 0.1 % of
  // the vibration energy (measured 2-3e-4: BDF2's numerical dissipation).
  EXPECT_LT(worst_energy_error, 1e-3 * energy0) << "mode " << mode;
}

INSTANTIATE_TEST_SUITE_P(Modes, PinnedChainModes, ::testing::Values(1, 2, 3));

}  // namespace
}  // namespace beltcore

namespace beltcore {
namespace {

// The rotation turned by a small angle without the math library, against the library's
// cosine and sine of the sum in extended precision, over angles of many turns.
TEST(Planar, TurnedByMatchesTheLibrary) {
  double worst = 0.0;
  for (int i = -200; i <= 200; ++i) {
    const double theta0 = 0.2537 * i;  // up to 51 rad
    const planar::Rotation<double> r0 = planar::rotation(theta0);
    for (int j = -64; j <= 64; ++j) {
      const double d = planar::kTurnSeriesAngle * j / 64.0;
      const planar::Rotation<double> r = planar::turned_by(r0, d);
      const long double sum = static_cast<long double>(theta0) + static_cast<long double>(d);
      worst = std::max({worst, std::abs(static_cast<double>(r.c - std::cos(sum))),
                        std::abs(static_cast<double>(r.s - std::sin(sum)))});
    }
  }
  RecordProperty("worst_in_epsilons",
                 std::to_string(worst / std::numeric_limits<double>::epsilon()));
  // The reference's own rounding (half an ulp each of cos and sin) through two products
  // and a sum: an ulp or two of 1 (epsilon 2.2e-16). Measured: 0.89 epsilon.
  EXPECT_LT(worst, 2.0 * std::numeric_limits<double>::epsilon()) << worst;
}

// The pinned chain ringing in its first mode, run twice with options that should not
// change the solution (`vary` sets them for the second run): each run's velocity probe
// over six periods, their statistics, the first run's largest error against the closed
// form v0 cos(2 pi f t) (the chain starts in its mode, all kinetic) and the runs' largest
// difference.
struct RingingPair {
  std::vector<IntegratorStats> runs;
  double v0 = 0.0, error = 0.0, difference = 0.0;
};
RingingPair ring_twice(const std::function<void(IntegratorOptions&, bool)>& vary) {
  PinnedChain chain;
  const double f = chain.mode_frequency_hz(1);
  std::vector<std::vector<double>> histories;
  RingingPair pair;
  for (const bool second : {false, true}) {
    MultibodySystem sys = chain.build();
    std::vector<double> y;
    chain.initial_state(sys, 1, 1e-3, y);
    std::vector<double> yp = sys.consistent_derivatives(0.0, y.data());
    IntegratorOptions options;
    options.relative_tolerance = 1e-5;
    options.absolute_tolerance = 1e-10;
    options.max_order = 2;
    vary(options, second);
    const int probe = sys.free_count() + sys.free_index(0, 1);
    std::vector<double> history;
    pair.runs.push_back(integrate(
        sys, 0.0, y, yp, 0.0, 1.0 / (200.0 * f), 1200, options,
        [&](long, double, const double* ys, const double*) { history.push_back(ys[probe]); }));
    histories.push_back(history);
  }
  pair.v0 = histories[0][0];
  for (std::size_t k = 0; k < histories[0].size(); ++k) {
    const double exact = pair.v0 * std::cos(2.0 * M_PI * static_cast<double>(k) / 200.0);
    pair.error = std::max(pair.error, std::abs(histories[0][k] - exact));
    pair.difference = std::max(pair.difference, std::abs(histories[1][k] - histories[0][k]));
  }
  return pair;
}

// A setup for a new cj alone refreshes the iteration matrix from the last dF/dy (dF/dy'
// is constant here): Newton's matrix changes, not the error control, so the ringing
// chain follows the run that evaluates dF/dy at every setup far closer than either
// follows the closed form, with most setups reusing it.
TEST(Multibody, ReusedJacobianFollowsTheSameSolution) {
  const RingingPair p =
      ring_twice([](IntegratorOptions& o, bool second) { o.reuse_jacobian = second; });
  RecordProperty("error", std::to_string(p.error / std::abs(p.v0)));
  RecordProperty("difference", std::to_string(p.difference / std::abs(p.v0)));
  EXPECT_EQ(p.runs[0].jacobian_reuses, 0);
  EXPECT_GT(p.runs[1].jacobian_reuses, p.runs[1].jacobian_evaluations / 2);
  // Measured: error 2.1 % of v0 (the joint compliance's and BDF2's phase over six
  // periods), difference 0.045 %.
  EXPECT_LT(p.difference, 0.1 * p.error)
      << p.difference / std::abs(p.v0) << " " << p.error / std::abs(p.v0);
}

// The pinned chain's iteration matrix is a chain of bodies: factorised by blocks or by
// KLU, the solves differ by rounding, which moves the steps a little: two solutions
// within the error control, as above.
TEST(Multibody, ChainFactorisationFollowsTheSameSolution) {
  const RingingPair p =
      ring_twice([](IntegratorOptions& o, bool second) { o.chain_factorisation = second; });
  RecordProperty("difference", std::to_string(p.difference / std::abs(p.v0)));
  EXPECT_EQ(p.runs[0].chain_factorisations, 0);
  EXPECT_EQ(p.runs[1].chain_factorisations, p.runs[1].jacobian_evaluations);
  // Measured: difference 0.017 % of v0 (error 2.1 %).
  EXPECT_LT(p.difference, 0.1 * p.error)
      << p.difference / std::abs(p.v0) << " " << p.error / std::abs(p.v0);
}

}  // namespace
}  // namespace beltcore
