#include "beltcore/march/simulate.hpp"

#include <algorithm>
#include <cmath>

#include "beltcore/common/error.hpp"

namespace beltcore {

namespace {

int output_kind(ContactPoint p) {
  switch (p) {
    case ContactPoint::kFlankFront:
    case ContactPoint::kFlankRear:
      return kFlank;
    case ContactPoint::kTip:
    case ContactPoint::kPlainTip:
      return kTip;
    case ContactPoint::kLandRear:
    case ContactPoint::kLandFront:
      return kLand;
    case ContactPoint::kBack:
      return kBack;
  }
  return kBack;
}

}  // namespace

SimulationResult simulate_window(BeltModel& model, double t_first_s, double dt_s, long samples,
                                 const Progress& progress,
                                 const std::function<bool(double)>& interrupted) {
  MultibodySystem& sys = *model.system;
  const SimulationSpec& sim = model.spec.simulation;
  const int N = model.teeth, P = model.pulleys, n = sys.free_count();
  SimulationResult r;
  r.teeth = N;
  r.pulleys = P;
  r.settle_s = t_first_s;
  r.time_s.reserve(samples);
  r.tooth_state.reserve(static_cast<std::size_t>(samples) * N * 6);
  r.contact_force_n.reserve(static_cast<std::size_t>(samples) * N * kContactKinds);
  r.contact_pulley.reserve(static_cast<std::size_t>(samples) * N * kContactKinds);
  r.contact_force_peak_n.reserve(static_cast<std::size_t>(samples) * N);
  r.contact_peak_pulley.reserve(static_cast<std::size_t>(samples) * N);
  r.cord_force_n.reserve(static_cast<std::size_t>(samples) * N);
  r.energy_j.reserve(samples);

  // Tolerances: positions atol, rotations atol / pitch, velocities their own atol (the
  // teeth's rotation rates per pitch).
  IntegratorOptions options;
  options.relative_tolerance = sim.relative_tolerance;
  options.max_order = sim.max_order;
  options.max_step_s = sim.max_step_s;
  options.jacobian_cj_change = sim.jacobian_cj_change;
  options.min_step_growth = sim.min_step_growth;
  options.reuse_jacobian = sim.reuse_jacobian;
  options.absolute_tolerances.assign(2 * n, sim.absolute_tolerance_m);
  const int bodies = static_cast<int>(sys.bodies().size());
  for (int b = 0; b < bodies; ++b) {
    const int k = sys.free_index(b, 2);
    if (k >= 0) options.absolute_tolerances[k] = sim.absolute_tolerance_m / model.spec.belt.pitch_m;
  }
  for (int i = 0; i < n; ++i) options.absolute_tolerances[n + i] = sim.velocity_tolerance_m_per_s;
  for (int b = 0; b < bodies; ++b) {
    const int k = sys.free_index(b, 2);
    if (k >= 0) options.absolute_tolerances[n + k] /= model.spec.belt.pitch_m;
  }

  std::vector<double> y = model.y0, yp = model.yp0;
  sys.initialise_modes(0.0, y.data());
  const double t_end = t_first_s + dt_s * static_cast<double>(samples - 1);

  // The contact elements: [first_contact, contacts_end), each of one chain link (of the
  // tooth link / L) with one pulley.
  const int L = model.links_per_pitch;
  if (L > 1) r.link_state.reserve(static_cast<std::size_t>(samples) * N * L * 6);
  const int contacts_end = model.first_contact + static_cast<int>(model.contact_link.size());
  auto tooth_of = [&](int e) { return model.contact_link[e - model.first_contact] / L; };
  auto pulley_of = [&](int e) { return model.contact_pulley[e - model.first_contact]; };
  // Each tooth's largest total normal contact force since the last sample, and the
  // pulley with the larger part of it, over the states the march accepts from the first
  // sample on: the contacts in touch (awake) at each, summed over the pitch's links.
  std::vector<double> peak(N, 0.0), load(N, 0.0), part(N, 0.0);
  std::vector<std::int8_t> peak_with(N, -1), load_with(N, -1);
  std::vector<int> touched, pairs;
  std::vector<double> pair_load(static_cast<std::size_t>(N) * P, 0.0);
  std::vector<double> pair_spring(static_cast<std::size_t>(N) * P, 0.0);
  std::vector<char> pair_seen(static_cast<std::size_t>(N) * P, 0);
  r.contact_force_elastic_peak_n.assign(static_cast<std::size_t>(N) * P, 0.0);
  auto track = [&](double t, const double* ys, const double*) {
    if (t < t_first_s) return;
    double z[kElementInputs], normals[ToothPulleyContact::kMaxPoints];
    double elastic[ToothPulleyContact::kMaxPoints];
    touched.clear();
    pairs.clear();
    // (The awake list ascends; the contacts are the elements [first_contact, contacts_end).)
    const std::vector<int>& awake = sys.awake_elements();
    const auto end = std::lower_bound(awake.begin(), awake.end(), contacts_end);
    for (auto it = std::lower_bound(awake.begin(), end, model.first_contact); it != end; ++it) {
      const int e = *it;
      const auto& contact = static_cast<const ToothPulleyContact&>(*sys.elements()[e]);
      sys.element_inputs(e, t, ys, z);
      contact.normal_forces(z, normals, elastic);
      double sum = 0.0, spring = 0.0;
      for (int k = 0; k < contact.point_count(); ++k) {
        sum += std::max(normals[k], 0.0);
        spring += elastic[k];
      }
      const int pair = tooth_of(e) * P + pulley_of(e);
      if (!pair_seen[pair]) pair_seen[pair] = 1, pairs.push_back(pair);
      pair_spring[pair] += spring;
      pair_load[pair] += sum;
    }
    for (const int pair : pairs) {
      double& spring_peak = r.contact_force_elastic_peak_n[pair];
      spring_peak = std::max(spring_peak, pair_spring[pair]);
      const double sum = pair_load[pair];
      pair_spring[pair] = pair_load[pair] = 0.0;
      pair_seen[pair] = 0;
      if (!(sum > 0.0)) continue;
      const int i = pair / P;
      if (load_with[i] < 0) touched.push_back(i);
      if (sum > part[i]) {
        part[i] = sum;
        load_with[i] = static_cast<std::int8_t>(pair % P);
      }
      load[i] += sum;
    }
    for (const int i : touched) {
      if (load[i] > peak[i]) {
        peak[i] = load[i];
        peak_with[i] = load_with[i];
      }
      load[i] = part[i] = 0.0;
      load_with[i] = -1;
    }
  };

  // One sample: states, per-tooth contact forces by kind, cord forces, pulley loads.
  auto observe = [&](long, double t, const double* ys, const double*) {
    r.time_s.push_back(t);
    r.energy_j.push_back(sys.kinetic_energy(t, ys) + sys.potential_energy(t, ys));
    double z[kElementInputs], f[6], normals[ToothPulleyContact::kMaxPoints];
    for (int i = 0; i < N; ++i) {
      double q[3], u[3];
      sys.body_state(model.tooth_body(i), t, ys, q, u);
      r.tooth_state.insert(r.tooth_state.end(), {q[0], q[1], q[2], u[0], u[1], u[2]});
    }
    for (int k = 0; L > 1 && k < N * L; ++k) {
      double q[3], u[3];
      sys.body_state(k, t, ys, q, u);  // link k is body k
      r.link_state.insert(r.link_state.end(), {q[0], q[1], q[2], u[0], u[1], u[2]});
    }
    std::vector<double> torque(P, 0.0), hub(2 * P, 0.0);
    const std::size_t first_force = r.contact_force_n.size();
    r.contact_force_n.resize(first_force + static_cast<std::size_t>(N) * kContactKinds, 0.0);
    r.contact_pulley.resize(first_force + static_cast<std::size_t>(N) * kContactKinds, -1);
    for (int e = model.first_contact; e < contacts_end; ++e) {
      const auto& contact = static_cast<const ToothPulleyContact&>(*sys.elements()[e]);
      if (contact.dormant()) continue;  // no point in touch: no force
      const int i = tooth_of(e), j = pulley_of(e);
      double* force = &r.contact_force_n[first_force + static_cast<std::size_t>(i) * kContactKinds];
      std::int8_t* with =
          &r.contact_pulley[first_force + static_cast<std::size_t>(i) * kContactKinds];
      sys.element_inputs(e, t, ys, z);
      contact.normal_forces(z, normals);
      bool any = false;
      for (int k = 0; k < contact.point_count(); ++k) {
        if (normals[k] <= 0.0) continue;
        const int kind = output_kind(contact.point_kind(k));
        force[kind] += normals[k];
        with[kind] = static_cast<std::int8_t>(j);
        any = true;
      }
      if (!any) continue;
      contact.forces(t, z, f);
      hub[2 * j] += f[3];
      hub[2 * j + 1] += f[4];
      torque[j] += f[5];
    }
    for (int i = 0; i < N; ++i) {
      // Cord tension: the joint force after the pitch's last link, negative if it pushes
      // that link back.
      const int e = model.first_joint + i * L + L - 1;
      sys.element_inputs(e, t, ys, z);
      sys.elements()[e]->forces(t, z, f);
      const double along = f[0] * z[12] + f[1] * z[13];  // along element i's axis
      r.cord_force_n.push_back(std::copysign(std::hypot(f[0], f[1]), along));
    }
    r.contact_force_peak_n.insert(r.contact_force_peak_n.end(), peak.begin(), peak.end());
    r.contact_peak_pulley.insert(r.contact_peak_pulley.end(), peak_with.begin(), peak_with.end());
    std::fill(peak.begin(), peak.end(), 0.0);
    std::fill(peak_with.begin(), peak_with.end(), std::int8_t{-1});
    for (int j = 0; j < P; ++j) {
      double q[3], u[3];
      sys.body_state(model.pulley_body(j), t, ys, q, u);
      r.pulley_angle_rad.push_back(q[2]);
      r.pulley_speed_rad_per_s.push_back(u[2]);
      r.pulley_torque_n_m.push_back(torque[j]);
      r.hub_force_n.push_back(hub[2 * j]);
      r.hub_force_n.push_back(hub[2 * j + 1]);
    }
  };
  // Progress and interruption share the integrator's polling (also during settling).
  auto poll = [&](double t) {
    if (progress) progress(t, t_end);
    return interrupted ? interrupted(t) : false;
  };
  // Contact onsets, from the first sample on (the listener is cleared on the way out).
  struct ClearListener {
    MultibodySystem& sys;
    ~ClearListener() { sys.set_onset_listener({}); }
  } clear_listener{sys};
  sys.set_onset_listener([&](double t, int e, const ContactOnset& onset) {
    if (t < t_first_s || e < model.first_contact || e >= contacts_end) return;
    const auto& contact = static_cast<const ToothPulleyContact&>(*sys.elements()[e]);
    r.onset_time_s.push_back(t);
    r.onset_tooth.push_back(tooth_of(e));
    r.onset_pulley.push_back(static_cast<std::int8_t>(pulley_of(e)));
    r.onset_point.push_back(static_cast<std::int8_t>(contact.point_kind(onset.point)));
    r.onset_strike.push_back(onset.strike ? 1 : 0);
    r.onset_speed_m_per_s.push_back(onset.speed_m_per_s);
  });
  r.stats = integrate(sys, 0.0, y, yp, t_first_s, dt_s, samples, options, observe, poll, track);
  r.static_relaxation_iterations = model.static_relaxation.iterations;
  r.static_relaxation_residual = model.static_relaxation.residual;
  r.static_relaxation_converged = model.static_relaxation.residual < kRelaxTolerance;
  r.preload_steps = model.preload_iterations;
  r.final_state = y;
  return r;
}

SimulationResult simulate(BeltModel& model, const Progress& progress,
                          const std::function<bool(double)>& interrupted) {
  const SimulationSpec& sim = model.spec.simulation;
  if (!(model.driver_speed_rad_per_s > 0.0)) {
    throw InputError("pulley", "a simulation by revolutions needs a driving speed above 0");
  }
  const double revolution = 2.0 * M_PI / model.driver_speed_rad_per_s;
  const double settle = sim.settle_revolutions * revolution;
  const double dt = 1.0 / sim.sample_rate_hz;
  const long samples =
      static_cast<long>(std::floor(sim.record_revolutions * revolution * sim.sample_rate_hz)) + 1;
  return simulate_window(model, settle, dt, samples, progress, interrupted);
}

}  // namespace beltcore
