#include "beltcore/sampling/span_probes.hpp"

#include <algorithm>
#include <cmath>

#include "beltcore/common/error.hpp"
#include "beltcore/geometry/belt_path.hpp"
#include "beltcore/sampling/harmonics.hpp"

namespace beltcore {

std::vector<double> probe_positions(double length_m, double spacing_m) {
  BELTCORE_DEMAND(length_m > 0.0 && spacing_m > 0.0, "probe_positions needs positive lengths");
  const long n = std::max(1L, static_cast<long>(std::floor(length_m / spacing_m)));
  const double first = 0.5 * (length_m - static_cast<double>(n - 1) * spacing_m);
  std::vector<double> s(n);
  for (long k = 0; k < n; ++k) s[k] = first + static_cast<double>(k) * spacing_m;
  return s;
}

std::vector<SpanProbes> span_lines(const BeltModel& model) {
  const BeltPath path = compute_belt_path(model.placement.circles);
  std::vector<SpanProbes> lines;
  for (const PathSpan& span : path.spans) {
    SpanProbes line;
    line.from = span.from;
    line.to = span.to;
    line.start_m = span.start;
    line.end_m = span.end;
    line.normal = rot90(span.direction);
    line.length_m = span.length;
    line.position_m = probe_positions(span.length, model.spec.acoustics.probe_spacing_m);
    lines.push_back(std::move(line));
  }
  return lines;
}

namespace {

// Cubic through four points (x[k], y[k]) evaluated at x0 (Lagrange form).
double cubic(const double* x, const double* y, double x0) {
  double sum = 0.0;
  for (int a = 0; a < 4; ++a) {
    double weight = 1.0;
    for (int b = 0; b < 4; ++b) {
      if (b != a) weight *= (x0 - x[b]) / (x[a] - x[b]);
    }
    sum += weight * y[a];
  }
  return sum;
}

}  // namespace

void sample_lines(std::vector<SpanProbes>& lines, const ElementGeometry& element, int teeth,
                  const std::vector<double>& time_s, const std::vector<double>& tooth_state,
                  const std::vector<double>& analysis_frequencies_hz) {
  sample_lines(lines, std::vector<ElementGeometry>{element}, teeth, time_s, tooth_state,
               analysis_frequencies_hz);
}

void sample_lines(std::vector<SpanProbes>& lines, const std::vector<ElementGeometry>& links,
                  int link_count, const std::vector<double>& time_s,
                  const std::vector<double>& tooth_state,
                  const std::vector<double>& analysis_frequencies_hz) {
  const int N = link_count, L = static_cast<int>(links.size());
  const ElementGeometry& element = links[0];
  const long S = static_cast<long>(time_s.size());
  BELTCORE_DEMAND(static_cast<long>(tooth_state.size()) == S * N * 6, "tooth_state shape");
  for (SpanProbes& line : lines) {
    const long P = line.probes();
    line.point_m.resize(2 * P);
    const Eigen::Vector2d t = (line.end_m - line.start_m) / line.length_m;
    for (long p = 0; p < P; ++p) {
      const Eigen::Vector2d x = line.start_m + line.position_m[p] * t;
      line.point_m[2 * p] = x.x();
      line.point_m[2 * p + 1] = x.y();
    }
    line.displacement_m.assign(S * P, 0.0);
    line.velocity_m_per_s.assign(S * P, 0.0);
  }
  // Fulcrums in each link's centre-of-mass frame.
  std::vector<Eigen::Vector2d> rear, front;
  for (const ElementGeometry& g : links) {
    rear.emplace_back(-0.5 * g.pitch_m + g.fulcrum_offset_m, -g.centroid_offset_m);
    front.emplace_back(0.5 * g.pitch_m + g.fulcrum_offset_m, -g.centroid_offset_m);
  }
  std::vector<Eigen::Vector2d> node(N), node_velocity(N);
  std::vector<double> xi, eta, rate;
  for (long k = 0; k < S; ++k) {
    // Joint points: node i between element i's front and element i+1's rear fulcrum.
    auto point = [&](int i, const Eigen::Vector2d& local, Eigen::Vector2d* v) -> Eigen::Vector2d {
      const double* s = &tooth_state[(k * N + i) * 6];
      const double c = std::cos(s[2]), sn = std::sin(s[2]);
      const Eigen::Vector2d arm(c * local.x() - sn * local.y(), sn * local.x() + c * local.y());
      *v = Eigen::Vector2d(s[3], s[4]) + s[5] * rot90(arm);
      return Eigen::Vector2d(s[0], s[1]) + arm;
    };
    for (int i = 0; i < N; ++i) {
      Eigen::Vector2d va, vb;
      const Eigen::Vector2d a = point(i, front[i % L], &va);
      const Eigen::Vector2d b = point((i + 1) % N, rear[(i + 1) % L], &vb);
      node[i] = 0.5 * (a + b);
      node_velocity[i] = 0.5 * (va + vb);
    }
    for (SpanProbes& line : lines) {
      const Eigen::Vector2d t = (line.end_m - line.start_m) / line.length_m;
      const Eigen::Vector2d middle = 0.5 * (line.start_m + line.end_m);
      int m = 0;
      double best = INFINITY;
      for (int i = 0; i < N; ++i) {
        const double d = (node[i] - middle).squaredNorm();
        if (d < best) best = d, m = i;
      }
      // The contiguous run of joints along the span, a few pitches beyond each end.
      const double margin = 3.0 * element.chain_pitch();
      auto along = [&](int i) { return t.dot(node[i] - line.start_m); };
      int first = m, count = 1;
      while (count < N && along((first - 1 + N) % N) > -margin)
        first = (first - 1 + N) % N, ++count;
      int last = m;
      while (count < N && along((last + 1) % N) < line.length_m + margin) {
        last = (last + 1) % N, ++count;
      }
      xi.resize(count);
      eta.resize(count);
      rate.resize(count);
      for (int c = 0; c < count; ++c) {
        const int i = (first + c) % N;
        xi[c] = along(i);
        eta[c] = line.normal.dot(node[i] - line.start_m);
        rate[c] = line.normal.dot(node_velocity[i]);
      }
      if (count < 4) {
        throw IntegrationError("span probes: fewer than four joints along the span from pulley " +
                                   std::to_string(line.from) +
                                   " at t = " + format_number(time_s[k]) + " s",
                               time_s[k], 0);
      }
      const long P = line.probes();
      int j = 0;  // bracket: xi[j] <= s < xi[j + 1]
      for (long p = 0; p < P; ++p) {
        const double s = line.position_m[p];
        while (j + 2 < count && xi[j + 1] <= s) ++j;
        const int a = std::clamp(j - 1, 0, count - 4);
        line.displacement_m[k * P + p] = cubic(&xi[a], &eta[a], s);
        line.velocity_m_per_s[k * P + p] = cubic(&xi[a], &rate[a], s);
      }
    }
  }
  for (SpanProbes& line : lines) {
    const long P = line.probes();
    line.displacement_amplitude_m.clear();
    line.velocity_amplitude_m_per_s.clear();
    for (double f : analysis_frequencies_hz) {
      const auto d = harmonic_amplitudes(time_s, line.displacement_m.data(), P, f);
      const auto v = harmonic_amplitudes(time_s, line.velocity_m_per_s.data(), P, f);
      line.displacement_amplitude_m.insert(line.displacement_amplitude_m.end(), d.begin(), d.end());
      line.velocity_amplitude_m_per_s.insert(line.velocity_amplitude_m_per_s.end(), v.begin(),
                                             v.end());
    }
  }
}

void check_sampling(const BeltModel& model) {
  const SimulationSpec& sim = model.spec.simulation;
  const double revolution = 2.0 * M_PI / model.driver_speed_rad_per_s;
  const long samples =
      static_cast<long>(std::floor(sim.record_revolutions * revolution * sim.sample_rate_hz)) + 1;
  for (double f : model.spec.acoustics.analysis_frequencies_hz) {
    harmonic_window(f, samples, 1.0 / sim.sample_rate_hz);
  }
}

std::vector<SpanProbes> sample_spans(const BeltModel& model, const SimulationResult& result) {
  std::vector<SpanProbes> lines = span_lines(model);
  if (model.links_per_pitch > 1) {
    BELTCORE_DEMAND(!result.link_state.empty(), "a land-resolved belt's link states");
    sample_lines(lines, model.link_geometry, model.teeth * model.links_per_pitch, result.time_s,
                 result.link_state, model.spec.acoustics.analysis_frequencies_hz);
  } else {
    sample_lines(lines, model.element, model.teeth, result.time_s, result.tooth_state,
                 model.spec.acoustics.analysis_frequencies_hz);
  }
  return lines;
}

}  // namespace beltcore
