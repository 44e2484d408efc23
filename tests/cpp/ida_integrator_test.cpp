// IDA driver against closed forms: oscillator, index-1 DAE, bouncing ball events and the
// states the march accepts, exceptions through callbacks, a growing Jacobian pattern and
// interruption.
#include "beltcore/integrator/ida_integrator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace beltcore {
namespace {

// x'' = -w^2 x as y = [x, v]: F = [x' - v, v' + w^2 x].
class Oscillator : public DaeSystem {
 public:
  explicit Oscillator(double w) : w_(w) {}
  int size() const override { return 2; }
  ResidualStatus residual(double t, const double* y, const double* yp, double* r) override {
    if (throw_at_ > 0.0 && t > throw_at_) throw std::domain_error("boom");
    r[0] = yp[0] - y[1];
    r[1] = yp[1] + w_ * w_ * y[0];
    return ResidualStatus::kOk;
  }
  void jacobian(double, double cj, const double*, const double*,
                std::vector<Eigen::Triplet<double>>& out) override {
    out.emplace_back(0, 0, cj);
    out.emplace_back(0, 1, -1.0);
    out.emplace_back(1, 0, w_ * w_);
    out.emplace_back(1, 1, cj);
  }
  int jacobian_capacity() const override { return 4; }
  void differential_ids(double* id) const override { id[0] = id[1] = 1.0; }
  double throw_at_ = -1.0;

 private:
  double w_;
};

TEST(IdaIntegrator, OscillatorOnAnExactGrid) {
  const double w = 2 * M_PI * 3.0;
  Oscillator sys(w);
  std::vector<double> y{1.0, 0.0}, yp{0.0, -w * w};
  IntegratorOptions options;
  options.relative_tolerance = 1e-10;
  options.absolute_tolerance = 1e-12;
  const double t_first = 0.05, dt = 1e-3;
  long calls = 0;
  double worst = 0.0;
  const IntegratorStats stats =
      integrate(sys, 0.0, y, yp, t_first, dt, 1000, options,
                [&](long k, double t, const double* ys, const double*) {
                  EXPECT_EQ(k, calls);
                  EXPECT_EQ(t, t_first + static_cast<double>(k) * dt);  // exact, not accumulated
                  worst = std::max(worst, std::abs(ys[0] - std::cos(w * t)));
                  ++calls;
                });
  EXPECT_EQ(calls, 1000);
  EXPECT_LT(worst, 1e-7);  // three periods at rtol 1e-10
  EXPECT_GT(stats.steps, 0);
  EXPECT_GT(stats.jacobian_evaluations, 0);
  EXPECT_GE(stats.residual_evaluations, stats.steps);
  EXPECT_GE(stats.wall_s, 0.0);
  EXPECT_EQ(stats.events, 0);
  // The final state is handed back: cos and -w sin at the last sample time.
  const double t_end = t_first + 999 * dt;
  EXPECT_NEAR(y[0], std::cos(w * t_end), 1e-7);
}

// Index 1: x' = -x + z, 0 = z - 2x, so x = x0 e^t and z = 2x. Start from an inconsistent
// z and x'; IDACalcIC repairs them.
class IndexOne : public DaeSystem {
 public:
  int size() const override { return 2; }
  ResidualStatus residual(double, const double* y, const double* yp, double* r) override {
    r[0] = yp[0] + y[0] - y[1];
    r[1] = y[1] - 2.0 * y[0];
    return ResidualStatus::kOk;
  }
  void jacobian(double, double cj, const double*, const double*,
                std::vector<Eigen::Triplet<double>>& out) override {
    out.emplace_back(0, 0, cj + 1.0);
    out.emplace_back(0, 1, -1.0);
    out.emplace_back(1, 0, -2.0);
    out.emplace_back(1, 1, 1.0);
  }
  int jacobian_capacity() const override { return 4; }
  void differential_ids(double* id) const override {
    id[0] = 1.0;
    id[1] = 0.0;
  }
};

TEST(IdaIntegrator, ConsistentInitialConditionsForAlgebraicComponents) {
  IndexOne sys;
  std::vector<double> y{0.5, 7.0}, yp{0.0, 0.0};
  IntegratorOptions options;
  options.compute_initial_conditions = true;
  options.relative_tolerance = 1e-9;
  options.absolute_tolerance = 1e-12;
  integrate(sys, 0.0, y, yp, 0.0, 0.1, 11, options,
            [&](long, double t, const double* ys, const double* yps) {
              EXPECT_NEAR(ys[0], 0.5 * std::exp(t), 1e-7 * std::exp(t));
              EXPECT_NEAR(ys[1], 2.0 * ys[0], 1e-9);
              EXPECT_NEAR(yps[0], ys[0], 1e-6 * std::exp(t));
            });
}

// Bouncing ball: h'' = -g, root h = 0 falling; the event reverses v with restitution e.
class Ball : public DaeSystem {
 public:
  int size() const override { return 2; }
  ResidualStatus residual(double, const double* y, const double* yp, double* r) override {
    r[0] = yp[0] - y[1];
    r[1] = yp[1] + g;
    return ResidualStatus::kOk;
  }
  void jacobian(double, double cj, const double*, const double*,
                std::vector<Eigen::Triplet<double>>& out) override {
    out.emplace_back(0, 0, cj);
    out.emplace_back(0, 1, -1.0);
    out.emplace_back(1, 1, cj);
  }
  int jacobian_capacity() const override { return 3; }
  void differential_ids(double* id) const override { id[0] = id[1] = 1.0; }
  int root_count() const override { return 1; }
  void roots(double, const double* y, const double*, double* g_out) override { g_out[0] = y[0]; }
  void root_directions(int* d) const override { d[0] = -1; }
  bool handle_event(double t, const int* found, double* y, double* yp) override {
    EXPECT_EQ(found[0], -1);
    impacts.push_back(t);
    y[0] = 0.0;
    y[1] = -e * y[1];
    yp[0] = y[1];
    yp[1] = -g;
    return true;
  }
  double g = 9.81, e = 0.8;
  std::vector<double> impacts;
};

TEST(IdaIntegrator, EventsAtClosedFormTimes) {
  Ball ball;
  const double h0 = 1.0;
  std::vector<double> y{h0, 0.0}, yp{0.0, -ball.g};
  IntegratorOptions options;
  options.relative_tolerance = 1e-10;
  options.absolute_tolerance = 1e-12;
  const IntegratorStats stats =
      integrate(ball, 0.0, y, yp, 0.0, 0.01, 200, options, [](long, double, auto, auto) {});
  const double t1 = std::sqrt(2 * h0 / ball.g), v1 = ball.g * t1;
  const double t2 = t1 + 2 * ball.e * v1 / ball.g;
  const double t3 = t2 + 2 * ball.e * ball.e * v1 / ball.g;
  ASSERT_GE(ball.impacts.size(), 3u);
  EXPECT_NEAR(ball.impacts[0], t1, 1e-8);
  EXPECT_NEAR(ball.impacts[1], t2, 1e-8);
  EXPECT_NEAR(ball.impacts[2], t3, 1e-8);
  // Impacts within [0, 1.99 s]: a geometric series of flight times.
  long expected = 0;
  for (double t = t1, flight = 2 * ball.e * v1 / ball.g; t <= 1.99; t += flight, flight *= ball.e) {
    ++expected;
  }
  EXPECT_EQ(stats.events, expected);
  EXPECT_EQ(stats.reinitialisations, expected);
}

TEST(IdaIntegrator, AcceptedStatesInTimeOrderWithEachRestart) {
  // The march reports t0, every checked interval's end and every re-initialisation's
  // state under its new modes (here: just after an impact, the velocity reversed).
  Ball ball;
  std::vector<double> y{1.0, 0.0}, yp{0.0, -ball.g};
  IntegratorOptions options;
  options.relative_tolerance = 1e-10;
  options.absolute_tolerance = 1e-12;
  std::vector<double> times, heights, speeds;
  std::vector<double> sampled;
  const IntegratorStats stats = integrate(
      ball, 0.0, y, yp, 0.0, 0.01, 201, options,
      [&](long, double t, auto, auto) { sampled.push_back(t); }, {},
      [&](double t, const double* ys, const double*) {
        // The samples before t observed (at a sample, the observer comes after).
        const double before = t > 0.0 ? std::max(1.0, std::ceil(t / 0.01 - 1e-9)) : 0.0;
        EXPECT_EQ(sampled.size(), static_cast<std::size_t>(before)) << "at t = " << t;
        times.push_back(t);
        heights.push_back(ys[0]);
        speeds.push_back(ys[1]);
      });
  ASSERT_FALSE(times.empty());
  EXPECT_EQ(times.front(), 0.0);
  EXPECT_TRUE(std::is_sorted(times.begin(), times.end()));
  EXPECT_DOUBLE_EQ(times.back(), 2.0);
  // One state per IDA step at least (a sample inside a step splits it), plus t0 and the
  // restarts.
  EXPECT_GE(static_cast<long>(times.size()), 1 + stats.steps + stats.reinitialisations);
  ASSERT_EQ(ball.impacts.size(), 3u);        // within 2 s: at 0.45, 1.17 and 1.75 s
  double rising = ball.g * ball.impacts[0];  // the first impact's speed
  for (const double impact : ball.impacts) {
    const auto at = std::find(times.begin(), times.end(), impact);
    ASSERT_NE(at, times.end()) << "impact at " << impact;
    const std::size_t k = static_cast<std::size_t>(at - times.begin());
    // The restart's state: on the ground, rising at e times the impact speed.
    rising *= ball.e;
    EXPECT_EQ(heights[k], 0.0);
    EXPECT_NEAR(speeds[k], rising, 1e-6) << "impact at " << impact;
  }
}

// A clock y = t with four roots: t - 0.25 (rising), 0.5 - t (falling), t - (0.5 + 1e-6)
// (either way) and t - 0.75 watched for falling crossings only (never reported). Events
// come without a re-initialisation, so IDA's steps span several of them; the location
// evaluates only the roots that crossed (roots_of), and each event is reported once, at
// its time, on the crossed side.
class Clock : public DaeSystem {
 public:
  int size() const override { return 1; }
  ResidualStatus residual(double, const double*, const double* yp, double* r) override {
    r[0] = yp[0] - 1.0;
    return ResidualStatus::kOk;
  }
  void jacobian(double, double cj, const double*, const double*,
                std::vector<Eigen::Triplet<double>>& out) override {
    out.emplace_back(0, 0, cj);
  }
  int jacobian_capacity() const override { return 1; }
  void differential_ids(double* id) const override { id[0] = 1.0; }
  int root_count() const override { return 4; }
  void roots(double, const double* y, const double*, double* g) override {
    ++full;
    g[0] = y[0] - 0.25;
    g[1] = 0.5 - y[0];
    g[2] = y[0] - (0.5 + 1e-6);
    g[3] = y[0] - 0.75;
  }
  void roots_of(double t, const double* y, const double* yp, const std::vector<int>& slots,
                double* g) override {
    double all[4];
    roots(t, y, yp, all);
    --full;
    for (const int i : slots) g[i] = all[i], ++partial;
  }
  void root_directions(int* d) const override { d[0] = 1, d[1] = -1, d[2] = 0, d[3] = -1; }
  bool handle_event(double t, const int* found, double* y, double*) override {
    times.push_back(t);
    states.push_back(y[0]);
    found_.push_back({found[0], found[1], found[2], found[3]});
    return false;
  }
  long full = 0, partial = 0;
  std::vector<double> times, states;
  std::vector<std::array<int, 4>> found_;
};

TEST(IdaIntegrator, DirectedEventsLocatedOnTheCrossedRootsAlone) {
  Clock clock;
  std::vector<double> y{0.0}, yp{1.0};
  IntegratorOptions options;
  const IntegratorStats stats =
      integrate(clock, 0.0, y, yp, 0.0, 0.5, 3, options, [](long, double, auto, auto) {});
  ASSERT_EQ(clock.times.size(), 3u);
  EXPECT_EQ(stats.events, 3);
  EXPECT_EQ(stats.reinitialisations, 0);
  const double at[3] = {0.25, 0.5, 0.5 + 1e-6};
  const std::array<int, 4> found[3] = {{1, 0, 0, 0}, {0, -1, 0, 0}, {0, 0, 1, 0}};
  for (int e = 0; e < 3; ++e) {
    // On the crossed side, within the event time tolerance (1e-9 of the step searched).
    EXPECT_GE(clock.states[e], at[e]);
    EXPECT_NEAR(clock.times[e], at[e], 1e-9);
    EXPECT_EQ(clock.found_[e], found[e]) << "event " << e;
  }
  EXPECT_NEAR(y[0], 1.0, 1e-12);
  // Full evaluations: one at the start, one per step end or sample, one before and one
  // after each event; the iterates of the location evaluate the crossed root alone.
  EXPECT_LE(clock.full, 1 + stats.steps + 3 + 2 * stats.events);
  EXPECT_GT(clock.partial, 0);
}

TEST(IdaIntegrator, CallbackExceptionsAreRethrownUnchanged) {
  Oscillator sys(10.0);
  sys.throw_at_ = 0.3;
  std::vector<double> y{1.0, 0.0}, yp{0.0, -100.0};
  try {
    integrate(sys, 0.0, y, yp, 0.0, 0.1, 10, IntegratorOptions{}, [](long, double, auto, auto) {});
    FAIL() << "no exception";
  } catch (const std::domain_error& e) {
    EXPECT_STREQ(e.what(), "boom");
  }
}

// Two oscillators, uncoupled until an event at t = 0.5 s switches on a coupling: the
// Jacobian gains entries beyond its first capacity. After the switch the pair obeys
// x1'' = -w^2 x1 + k (x2 - x1), x2'' = -w^2 x2 + k (x1 - x2); with x2 = 0 and v2 = 0 at
// the switch, the mean mode (x1 + x2)/2 keeps frequency w.
class Switched : public DaeSystem {
 public:
  int size() const override { return 4; }
  ResidualStatus residual(double, const double* y, const double* yp, double* r) override {
    const double c = coupled ? k : 0.0;
    r[0] = yp[0] - y[2];
    r[1] = yp[1] - y[3];
    r[2] = yp[2] + w * w * y[0] - c * (y[1] - y[0]);
    r[3] = yp[3] + w * w * y[1] - c * (y[0] - y[1]);
    return ResidualStatus::kOk;
  }
  void jacobian(double, double cj, const double*, const double*,
                std::vector<Eigen::Triplet<double>>& out) override {
    const double c = coupled ? k : 0.0;
    out.emplace_back(0, 0, cj);
    out.emplace_back(0, 2, -1.0);
    out.emplace_back(1, 1, cj);
    out.emplace_back(1, 3, -1.0);
    out.emplace_back(2, 2, cj);
    out.emplace_back(3, 3, cj);
    out.emplace_back(2, 0, w * w + c);
    out.emplace_back(3, 1, w * w + c);
    if (coupled) {
      out.emplace_back(2, 1, -c);
      out.emplace_back(3, 0, -c);
    }
  }
  int jacobian_capacity() const override { return 8; }
  void differential_ids(double* id) const override {
    for (int i = 0; i < 4; ++i) id[i] = 1.0;
  }
  int root_count() const override { return 1; }
  void roots(double t, const double*, const double*, double* g) override { g[0] = t - 0.5; }
  bool handle_event(double, const int*, double*, double*) override {
    coupled = true;
    return true;
  }
  double w = 2 * M_PI, k = 30.0;
  bool coupled = false;
};

TEST(IdaIntegrator, GrowingJacobianPattern) {
  Switched sys;
  std::vector<double> y{1.0, 0.0, 0.0, 0.0}, yp{0.0, 0.0, -sys.w * sys.w, 0.0};
  IntegratorOptions options;
  options.relative_tolerance = 1e-10;
  options.absolute_tolerance = 1e-12;
  double worst = 0.0;
  integrate(sys, 0.0, y, yp, 0.0, 0.01, 150, options, [&](long, double t, const double* ys, auto) {
    if (t <= 0.5) {
      worst = std::max(worst, std::abs(ys[0] - std::cos(sys.w * t)));
    } else {
      // Mean mode from its state at 0.5 s: x1 = cos(pi) = -1, v1 = 0, x2 = v2 = 0.
      const double mean = 0.5 * (ys[0] + ys[1]);
      worst = std::max(worst, std::abs(mean - (-0.5) * std::cos(sys.w * (t - 0.5))));
    }
  });
  EXPECT_TRUE(sys.coupled);
  EXPECT_LT(worst, 1e-7);
}

TEST(IdaIntegrator, InterruptionStopsTheRun) {
  Oscillator sys(10.0);
  std::vector<double> y{1.0, 0.0}, yp{0.0, -100.0};
  long seen = 0;
  try {
    integrate(
        sys, 0.0, y, yp, 0.0, 0.1, 10, IntegratorOptions{},
        [&](long, double, auto, auto) { ++seen; }, [&](double) { return seen >= 3; });
    FAIL() << "no exception";
  } catch (const IntegrationError& e) {
    EXPECT_NE(std::string(e.what()).find("interrupted"), std::string::npos);
  }
  EXPECT_EQ(seen, 3);
  // Between two samples far apart the integrator still polls (every 200 residuals).
  double polled_at = -1.0;
  try {
    integrate(
        sys, 0.0, y, yp, 0.0, 100.0, 2, IntegratorOptions{}, [](long, double, auto, auto) {},
        [&](double t) {
          polled_at = t;
          return t > 1.0;
        });
    FAIL() << "no exception";
  } catch (const IntegrationError& e) {
    EXPECT_NE(std::string(e.what()).find("interrupted"), std::string::npos);
  }
  EXPECT_GT(polled_at, 1.0);
  EXPECT_LT(polled_at, 50.0);
}

// The steps allowed between two output times follow the interval's length: a 20 s settle
// at steps of at most 0.1 ms (200,000 steps) before the first sample, which the fixed
// 100,000 steps per sample stopped. Without the per-step part the fixed limit still holds.
TEST(IdaIntegrator, StepLimitFollowsTheSimulatedTime) {
  Oscillator sys(2 * M_PI);
  std::vector<double> y{1.0, 0.0}, yp{0.0, -4 * M_PI * M_PI};
  IntegratorOptions options;
  options.max_step_s = 1e-4;
  const IntegratorStats stats =
      integrate(sys, 0.0, y, yp, 20.0, 0.01, 3, options, [](long, double, auto, auto) {});
  EXPECT_GE(stats.steps, 200000);
  EXPECT_NEAR(y[0], std::cos(2 * M_PI * 20.02), 1e-3);
  options.max_steps_per_max_step = 0;
  try {
    integrate(sys, 0.0, y, yp, 20.0, 0.01, 3, options, [](long, double, auto, auto) {});
    FAIL() << "no exception";
  } catch (const IntegrationError& e) {
    EXPECT_EQ(std::string(e.what()).substr(0, 50),
              "more than 100000 steps before the output time 20 s");
  }
}

}  // namespace
}  // namespace beltcore
