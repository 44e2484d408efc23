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

// The integrator's settings from the spec: positions atol, rotations atol / pitch,
// velocities their own atol (the teeth's rotation rates per pitch).
IntegratorOptions integrator_options(const BeltModel& model) {
  const MultibodySystem& sys = *model.system;
  const SimulationSpec& sim = model.spec.simulation;
  const int n = sys.free_count();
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
  return options;
}

// What simulate_window records into a SimulationResult: the samples (sample), the running
// peaks between them over the states the march accepts (track) and the contact onsets
// (onset), each from the first sample time on.
class Recorder {
 public:
  Recorder(const BeltModel& model, double t_first_s, long samples, SimulationResult& r)
      : model_(model),
        sys_(*model.system),
        t_first_s_(t_first_s),
        N_(model.teeth),
        P_(model.pulleys),
        L_(model.links_per_pitch),
        contacts_end_(model.first_contact + static_cast<int>(model.contact_link.size())),
        r_(r),
        peak_(N_, 0.0),
        load_(N_, 0.0),
        part_(N_, 0.0),
        peak_with_(N_, -1),
        load_with_(N_, -1),
        pair_load_(static_cast<std::size_t>(N_) * P_, 0.0),
        pair_spring_(static_cast<std::size_t>(N_) * P_, 0.0),
        pair_seen_(static_cast<std::size_t>(N_) * P_, 0) {
    r.teeth = N_;
    r.pulleys = P_;
    r.settle_s = t_first_s;
    r.time_s.reserve(samples);
    r.tooth_state.reserve(static_cast<std::size_t>(samples) * N_ * 6);
    r.contact_force_n.reserve(static_cast<std::size_t>(samples) * N_ * kContactKinds);
    r.contact_pulley.reserve(static_cast<std::size_t>(samples) * N_ * kContactKinds);
    r.contact_force_peak_n.reserve(static_cast<std::size_t>(samples) * N_);
    r.contact_peak_pulley.reserve(static_cast<std::size_t>(samples) * N_);
    r.cord_force_n.reserve(static_cast<std::size_t>(samples) * N_);
    r.energy_j.reserve(samples);
    if (L_ > 1) r.link_state.reserve(static_cast<std::size_t>(samples) * N_ * L_ * 6);
    r.contact_force_elastic_peak_n.assign(static_cast<std::size_t>(N_) * P_, 0.0);
  }

  // Each tooth's largest total normal contact force since the last sample, and the pulley
  // with the larger part of it, at an accepted state: the contacts in touch (awake) at
  // it, summed over the pitch's links; and each pair's largest elastic force.
  void track(double t, const double* ys) {
    if (t < t_first_s_) return;
    double z[kElementInputs], normals[ToothPulleyContact::kMaxPoints];
    double elastic[ToothPulleyContact::kMaxPoints];
    touched_.clear();
    pairs_.clear();
    // (The awake list ascends; the contacts are the elements [first_contact, contacts_end).)
    const std::vector<int>& awake = sys_.awake_elements();
    const auto end = std::lower_bound(awake.begin(), awake.end(), contacts_end_);
    for (auto it = std::lower_bound(awake.begin(), end, model_.first_contact); it != end; ++it) {
      const int e = *it;
      const auto& contact = static_cast<const ToothPulleyContact&>(*sys_.elements()[e]);
      sys_.element_inputs(e, t, ys, z);
      contact.normal_forces(z, normals, elastic);
      double sum = 0.0, spring = 0.0;
      for (int k = 0; k < contact.point_count(); ++k) {
        sum += std::max(normals[k], 0.0);
        spring += elastic[k];
      }
      const int pair = tooth_of(e) * P_ + pulley_of(e);
      if (!pair_seen_[pair]) pair_seen_[pair] = 1, pairs_.push_back(pair);
      pair_spring_[pair] += spring;
      pair_load_[pair] += sum;
    }
    for (const int pair : pairs_) {
      double& spring_peak = r_.contact_force_elastic_peak_n[pair];
      spring_peak = std::max(spring_peak, pair_spring_[pair]);
      const double sum = pair_load_[pair];
      pair_spring_[pair] = pair_load_[pair] = 0.0;
      pair_seen_[pair] = 0;
      if (!(sum > 0.0)) continue;
      const int i = pair / P_;
      if (load_with_[i] < 0) touched_.push_back(i);
      if (sum > part_[i]) {
        part_[i] = sum;
        load_with_[i] = static_cast<std::int8_t>(pair % P_);
      }
      load_[i] += sum;
    }
    for (const int i : touched_) {
      if (load_[i] > peak_[i]) {
        peak_[i] = load_[i];
        peak_with_[i] = load_with_[i];
      }
      load_[i] = part_[i] = 0.0;
      load_with_[i] = -1;
    }
  }

  // One sample: states, per-tooth contact forces by kind, cord forces, the peaks since the
  // last sample, pulley loads.
  void sample(double t, const double* ys) {
    r_.time_s.push_back(t);
    r_.energy_j.push_back(sys_.kinetic_energy(t, ys) + sys_.potential_energy(t, ys));
    for (int i = 0; i < N_; ++i) {
      double q[3], u[3];
      sys_.body_state(model_.tooth_body(i), t, ys, q, u);
      r_.tooth_state.insert(r_.tooth_state.end(), {q[0], q[1], q[2], u[0], u[1], u[2]});
    }
    for (int k = 0; L_ > 1 && k < N_ * L_; ++k) {
      double q[3], u[3];
      sys_.body_state(k, t, ys, q, u);  // link k is body k
      r_.link_state.insert(r_.link_state.end(), {q[0], q[1], q[2], u[0], u[1], u[2]});
    }
    std::vector<double> torque(P_, 0.0), hub(2 * P_, 0.0);
    sample_contacts(t, ys, torque, hub);
    sample_cords(t, ys);
    r_.contact_force_peak_n.insert(r_.contact_force_peak_n.end(), peak_.begin(), peak_.end());
    r_.contact_peak_pulley.insert(r_.contact_peak_pulley.end(), peak_with_.begin(),
                                  peak_with_.end());
    std::fill(peak_.begin(), peak_.end(), 0.0);
    std::fill(peak_with_.begin(), peak_with_.end(), std::int8_t{-1});
    for (int j = 0; j < P_; ++j) {
      double q[3], u[3];
      sys_.body_state(model_.pulley_body(j), t, ys, q, u);
      r_.pulley_angle_rad.push_back(q[2]);
      r_.pulley_speed_rad_per_s.push_back(u[2]);
      r_.pulley_torque_n_m.push_back(torque[j]);
      r_.hub_force_n.push_back(hub[2 * j]);
      r_.hub_force_n.push_back(hub[2 * j + 1]);
    }
  }

  // A contact onset at t of element e.
  void onset(double t, int e, const ContactOnset& onset) {
    if (t < t_first_s_ || e < model_.first_contact || e >= contacts_end_) return;
    const auto& contact = static_cast<const ToothPulleyContact&>(*sys_.elements()[e]);
    r_.onset_time_s.push_back(t);
    r_.onset_tooth.push_back(tooth_of(e));
    r_.onset_pulley.push_back(static_cast<std::int8_t>(pulley_of(e)));
    r_.onset_point.push_back(static_cast<std::int8_t>(contact.point_kind(onset.point)));
    r_.onset_strike.push_back(onset.strike ? 1 : 0);
    r_.onset_speed_m_per_s.push_back(onset.speed_m_per_s);
  }

 private:
  // The contact elements: [first_contact, contacts_end_), each of one chain link (of the
  // tooth link / L) with one pulley.
  int tooth_of(int e) const { return model_.contact_link[e - model_.first_contact] / L_; }
  int pulley_of(int e) const { return model_.contact_pulley[e - model_.first_contact]; }

  // The sample's contact forces by kind and their pulleys; the contacts' torque on each
  // pulley and force on its hub into torque (pulleys) and hub (pulleys x 2).
  void sample_contacts(double t, const double* ys, std::vector<double>& torque,
                       std::vector<double>& hub) {
    double z[kElementInputs], f[6], normals[ToothPulleyContact::kMaxPoints];
    const std::size_t first_force = r_.contact_force_n.size();
    r_.contact_force_n.resize(first_force + static_cast<std::size_t>(N_) * kContactKinds, 0.0);
    r_.contact_pulley.resize(first_force + static_cast<std::size_t>(N_) * kContactKinds, -1);
    for (int e = model_.first_contact; e < contacts_end_; ++e) {
      const auto& contact = static_cast<const ToothPulleyContact&>(*sys_.elements()[e]);
      if (contact.dormant()) continue;  // no point in touch: no force
      const int i = tooth_of(e), j = pulley_of(e);
      double* force =
          &r_.contact_force_n[first_force + static_cast<std::size_t>(i) * kContactKinds];
      std::int8_t* with =
          &r_.contact_pulley[first_force + static_cast<std::size_t>(i) * kContactKinds];
      sys_.element_inputs(e, t, ys, z);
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
  }

  // Cord tension: the joint force after each pitch's last link, negative if it pushes that
  // link back.
  void sample_cords(double t, const double* ys) {
    double z[kElementInputs], f[6];
    for (int i = 0; i < N_; ++i) {
      const int e = model_.first_joint + i * L_ + L_ - 1;
      sys_.element_inputs(e, t, ys, z);
      sys_.elements()[e]->forces(t, z, f);
      const double along = f[0] * z[12] + f[1] * z[13];  // along element i's axis
      r_.cord_force_n.push_back(std::copysign(std::hypot(f[0], f[1]), along));
    }
  }

  const BeltModel& model_;
  MultibodySystem& sys_;
  const double t_first_s_;
  const int N_, P_, L_, contacts_end_;
  SimulationResult& r_;
  // The running peaks (track): per tooth the peak and its pulley since the last sample,
  // the load and its largest part at the state being tracked; per tooth and pulley pair
  // (teeth x pulleys) the load and the springs' part at that state.
  std::vector<double> peak_, load_, part_;
  std::vector<std::int8_t> peak_with_, load_with_;
  std::vector<int> touched_, pairs_;
  std::vector<double> pair_load_, pair_spring_;
  std::vector<char> pair_seen_;
};

}  // namespace

SimulationResult simulate_window(BeltModel& model, double t_first_s, double dt_s, long samples,
                                 const Progress& progress,
                                 const std::function<bool(double)>& interrupted) {
  MultibodySystem& sys = *model.system;
  SimulationResult r;
  Recorder recorder(model, t_first_s, samples, r);
  const IntegratorOptions options = integrator_options(model);
  std::vector<double> y = model.y0, yp = model.yp0;
  sys.initialise_modes(0.0, y.data());
  const double t_end = t_first_s + dt_s * static_cast<double>(samples - 1);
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
  sys.set_onset_listener(
      [&](double t, int e, const ContactOnset& onset) { recorder.onset(t, e, onset); });
  r.stats = integrate(
      sys, 0.0, y, yp, t_first_s, dt_s, samples, options,
      [&](long, double t, const double* ys, const double*) { recorder.sample(t, ys); }, poll,
      [&](double t, const double* ys, const double*) { recorder.track(t, ys); });
  r.static_relaxation_iterations = model.static_relaxation.iterations;
  r.static_relaxation_residual = model.static_relaxation.residual;
  r.static_relaxation_converged = model.static_relaxation.converged;
  r.static_settle_rounds = model.settle_rounds;
  r.static_settled = model.settled;
  r.static_settle_change_n = model.settle_change_n;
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
