#include "beltcore/dynamics/multibody.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "beltcore/common/error.hpp"
#include "beltcore/dynamics/planar.hpp"

namespace beltcore {

PrescribedMotion PrescribedMotion::constant(double value) {
  return {[value](double) { return value; }, [](double) { return 0.0; }};
}

MultibodySystem::MultibodySystem(std::vector<Body> bodies,
                                 std::vector<std::unique_ptr<ForceElement>> elements)
    : bodies_(std::move(bodies)), elements_(std::move(elements)) {
  // Number the free coordinates body by body.
  index_.assign(3 * bodies_.size(), -1);
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    for (int k = 0; k < 3; ++k) {
      if (!bodies_[b].is_free(k)) continue;
      const double m = k < 2 ? bodies_[b].mass_kg : bodies_[b].inertia_kg_m2;
      BELTCORE_DEMAND(m > 0.0,
                      "a free coordinate needs a positive mass or inertia: " + bodies_[b].name);
      index_[3 * b + k] = free_count_++;
      mass_.push_back(m);
    }
  }
  const int body_count = static_cast<int>(bodies_.size());
  for (const auto& e : elements_) {
    BELTCORE_DEMAND(e->body_a() >= 0 && e->body_a() < body_count && e->body_b() >= -1 &&
                        e->body_b() < body_count,
                    "element body index out of range");
    if (e->root_count() > 0 && e->windowed_roots()) {
      pool_.offset.push_back(-1);  // a block of the pool while watched
      pool_.block_size = std::max(pool_.block_size, e->root_count());
    } else {
      pool_.offset.push_back(pool_.fixed);
      pool_.fixed += e->root_count();
    }
  }
  pool_.total = pool_.fixed;
  if (pool_.block_size > 0) root_refresh_interval_s_ = kRootRefreshInterval;
  list_watched();
  // Each element's inputs: a free coordinate's place in y, or a prescribed one's in the
  // cache (a missing body b reads the cache's trailing zero).
  dormant_.resize(elements_.size());
  for (std::size_t e = 0; e < elements_.size(); ++e) dormant_[e] = elements_[e]->dormant();
  list_awake();
  const int zero = static_cast<int>(6 * bodies_.size());
  work_.prescribed_state.assign(6 * bodies_.size() + 1, 0.0);
  for (int c = 0; c < static_cast<int>(index_.size()); ++c) {
    if (index_[c] < 0) prescribed_.push_back(c);
  }
  gather_map_.resize(elements_.size());
  flat_map_.resize(elements_.size());
  force_map_.resize(elements_.size());
  work_.force_sums.assign(free_count_ + 1, 0.0);
  work_.flat.assign(2 * free_count_ + work_.prescribed_state.size(), 0.0);
  jacobian_blocks_.resize(elements_.size());
  rotation_map_.resize(elements_.size());
  // Each body's angle in the flat array (the missing body's: the trailing zero).
  for (std::size_t b = 0; b <= bodies_.size(); ++b) {
    const int i = b < bodies_.size() ? index_[3 * b + 2] : -1;
    angle_flat_.push_back(b == bodies_.size() ? 2 * free_count_ + zero
                          : i >= 0            ? i
                                              : 2 * free_count_ + static_cast<int>(6 * b + 2));
  }
  work_.rotation_flat.assign(2 * angle_flat_.size(), 0.0);
  work_.rotation_flat[2 * bodies_.size()] = 1.0;  // the missing body's angle 0, for every pass
  // No reference yet (NaN angles): the first rotation of each body is the library's.
  work_.reference_angle.assign(angle_flat_.size(), std::numeric_limits<double>::quiet_NaN());
  work_.reference_cos.assign(angle_flat_.size(), 1.0);
  work_.reference_sin.assign(angle_flat_.size(), 0.0);
  work_.angles.assign(angle_flat_.size(), 0.0);
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const int ends[2] = {elements_[e]->body_a(), elements_[e]->body_b()};
    for (int j = 0; j < 12; ++j) {
      const int body = ends[j / 6], k = j % 3;
      const bool velocity = j % 6 >= 3;
      if (body < 0) {
        gather_map_[e][j] = -1 - zero;
        continue;
      }
      const int i = index_[3 * body + k];
      gather_map_[e][j] =
          i >= 0 ? (velocity ? free_count_ + i : i) : -1 - (6 * body + (velocity ? 3 : 0) + k);
    }
    for (int j = 0; j < 12; ++j) {
      const int from = gather_map_[e][j];
      flat_map_[e][j] = from >= 0 ? from : 2 * free_count_ + (-1 - from);
    }
    for (int o = 0; o < 6; ++o) {
      const int body = ends[o / 3];
      const int i = body >= 0 ? index_[3 * body + o % 3] : -1;
      force_map_[e][o] = i >= 0 ? i : free_count_;
    }
    for (int side = 0; side < 2; ++side) {
      rotation_map_[e][side] =
          2 * (ends[side] >= 0 ? ends[side] : static_cast<int>(bodies_.size()));
    }
    // The element's Jacobian block: its forces on free coordinates (0..5: a's, then b's),
    // by its free inputs (0..11), of its structure.
    JacobianBlock& block = jacobian_blocks_[e];
    const unsigned inputs = elements_[e]->jacobian_inputs();
    const unsigned outputs = elements_[e]->jacobian_outputs();
    for (int j = 0; j < 12; ++j) {
      if (gather_map_[e][j] >= 0 && (inputs >> j & 1u)) block.columns[block.column_count++] = j;
    }
    for (int o = 0; o < 6; ++o) {
      if (gather_map_[e][o < 3 ? o : o + 3] >= 0 && (outputs >> o & 1u)) {
        block.rows[block.row_count++] = o;
      }
    }
  }
  // visit_jacobian's order: 3 n kinematic and inertial entries, then the blocks.
  jacobian_offsets_.assign(elements_.size() + 1, 3 * free_count_);
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    jacobian_offsets_[e + 1] =
        jacobian_offsets_[e] + jacobian_blocks_[e].row_count * jacobian_blocks_[e].column_count;
  }
  work_.differentiated.assign(elements_.size(), 1);
}

void MultibodySystem::watch_all_roots() {
  pool_.fixed = 0;
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    pool_.offset[e] = pool_.fixed;
    pool_.fixed += elements_[e]->root_count();
  }
  pool_.total = pool_.fixed;
  pool_.block_size = pool_.watched = 0;
  pool_.free_blocks.clear();
  root_refresh_interval_s_ = 0.0;
  list_watched();
}

MultibodySystem::RootChange MultibodySystem::refresh_roots(double t, const double* y,
                                                           double horizon_s) {
  return refresh_roots(t, y, horizon_s, true);
}

MultibodySystem::RootChange MultibodySystem::refresh_roots(double t, const double* y,
                                                           double horizon_s, bool check) {
  if (pool_.block_size == 0) return RootChange::kNone;
  const RootChange change = assign_roots(t, y, horizon_s, check);
  if (change != RootChange::kNone) list_watched();
  return change;
}

MultibodySystem::RootChange MultibodySystem::assign_roots(double t, const double* y,
                                                          double horizon_s, bool check) {
  double z[kElementInputs];
  // Which windowed elements must be watched; release the others' blocks first.
  std::vector<int> wanted;
  bool reassigned = false;
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const ForceElement& element = *elements_[e];
    if (element.root_count() == 0 || !element.windowed_roots()) continue;
    gather_coordinates(work_, static_cast<int>(e), t, y, z);
    const bool watch = element.watch_roots(z, horizon_s);
    if (watch && pool_.offset[e] < 0) wanted.push_back(static_cast<int>(e));
    if (!watch && pool_.offset[e] >= 0) {
      pool_.free_blocks.push_back(pool_.offset[e]);
      pool_.offset[e] = -1;
      --pool_.watched;
      reassigned = true;
    }
  }
  RootChange change = reassigned ? RootChange::kReassigned : RootChange::kNone;
  if (wanted.size() > pool_.free_blocks.size()) {
    // Grow the pool by half as much again as is watched now (blocks keep their places).
    const int blocks = (pool_.total - pool_.fixed) / pool_.block_size;
    const int needed = pool_.watched + static_cast<int>(wanted.size());
    const int grown = std::max(blocks + 8, needed + needed / 2 + 8);
    for (int b = grown - 1; b >= blocks; --b)
      pool_.free_blocks.push_back(pool_.fixed + b * pool_.block_size);
    pool_.total = pool_.fixed + grown * pool_.block_size;
    change = RootChange::kResized;
  }
  std::vector<double> g(pool_.block_size);
  for (int e : wanted) {
    pool_.offset[e] = pool_.free_blocks.back();
    pool_.free_blocks.pop_back();
    ++pool_.watched;
    if (change == RootChange::kNone) change = RootChange::kReassigned;
    if (!check) continue;
    // A newly watched element must not have crossed a root unseen.
    gather(work_, e, t, y, z);
    elements_[e]->roots(t, z, g.data());
    for (int i = 0; i < elements_[e]->root_count(); ++i) {
      BELTCORE_DEMAND(g[i] > 0.0, "a contact changed mode while its roots were not watched (t = " +
                                      std::to_string(t) + " s)");
    }
  }
  return change;
}

void MultibodySystem::evaluate_prescribed(MultibodyWorkspace& w, double t) const {
  // Prescribed coordinates are evaluated once per time for all bodies (every element
  // reads them; the motion laws are std::functions with trigonometry inside).
  for (const int c : prescribed_) {
    const int b = c / 3, k = c % 3;
    w.prescribed_state[6 * b + k] = bodies_[b].prescribed[k].value(t);
    w.prescribed_state[6 * b + 3 + k] = bodies_[b].prescribed[k].rate(t);
  }
  w.prescribed_time = t;
  w.prescribed_valid = true;
}

void MultibodySystem::body_state(int body, double t, const double* y, double* q, double* u) {
  update_prescribed(work_, t);
  const int n = free_count_;
  for (int k = 0; k < 3; ++k) {
    const int i = index_[3 * body + k];
    q[k] = i >= 0 ? y[i] : work_.prescribed_state[6 * body + k];
    u[k] = i >= 0 ? y[n + i] : work_.prescribed_state[6 * body + 3 + k];
  }
}

void MultibodySystem::gather(MultibodyWorkspace& w, int element, double t, const double* y,
                             double* z) const {
  gather_coordinates(w, element, t, y, z);
  const std::array<int, 2>& at = rotation_map_[element];  // 2 x each body (or the missing)
  rotate_body(w, at[0] / 2, z[2]);
  rotate_body(w, at[1] / 2, z[8]);
  rotations_of(w, element, z);
}

void MultibodySystem::gather_coordinates(MultibodyWorkspace& w, int element, double t,
                                         const double* y, double* z) const {
  update_prescribed(w, t);
  const std::array<int, 12>& from = gather_map_[element];
  for (int j = 0; j < 12; ++j) {
    z[j] = from[j] >= 0 ? y[from[j]] : w.prescribed_state[-1 - from[j]];
  }
}

ResidualStatus MultibodySystem::residual(double t, const double* y, const double* yp, double* r) {
  const int n = free_count_;
  // Element forces first (into the velocity rows), then kinematics and inertia:
  // r = [q' - u ; M u' - f].
  generalized_forces(t, y, r + n);
  for (int i = 0; i < n; ++i) {
    r[i] = yp[i] - y[n + i];
    r[n + i] = mass_[i] * yp[n + i] - r[n + i];
  }
  return ResidualStatus::kOk;
}

template <typename Sink>
void MultibodySystem::visit_jacobian(MultibodyWorkspace& w, double t, double cj, const double* y,
                                     Sink&& sink) const {
  const int n = free_count_;
  // dF/dy + cj dF/dy' of the kinematic and inertial rows.
  for (int i = 0; i < n; ++i) {
    sink(i, i, cj);
    sink(i, n + i, -1.0);
    sink(n + i, n + i, cj * mass_[i]);
  }
  // Elements: -df/dz by forward automatic differentiation on each element's block (its
  // forces on free coordinates, by its free inputs). Every element contributes the same
  // entries at every call (zeros while dormant or inert).
  double z[kElementInputs];
  ElementAd z_ad[12];
  ElementAd f_ad[6];
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const ForceElement& element = *elements_[e];
    const std::array<int, 12>& from = gather_map_[e];
    bool live = false;
    if (y != nullptr && !dormant_[e]) {
      gather_coordinates(w, static_cast<int>(e), t, y, z);
      live = !element.inert(z);
    }
    if (y != nullptr) w.differentiated[e] = live ? 1 : 0;
    if (live) {
      for (int j = 0; j < 12; ++j) {
        z_ad[j].value() = z[j];
        z_ad[j].derivatives() = Eigen::Matrix<double, 12, 1>::Unit(j);
      }
      element.forces(t, z_ad, f_ad);
    }
    const JacobianBlock& block = jacobian_blocks_[e];
    for (int r = 0; r < block.row_count; ++r) {
      const int o = block.rows[r];
      const int row = n + from[o < 3 ? o : o + 3];  // the force's coordinate (its position)
      for (int c = 0; c < block.column_count; ++c) {
        const int j = block.columns[c];
        sink(row, from[j], live ? -f_ad[o].derivatives()[j] : 0.0);
      }
    }
  }
}

void MultibodySystem::jacobian(double t, double cj, const double* y, const double* /*yp*/,
                               std::vector<Eigen::Triplet<double>>& out) {
  visit_jacobian(work_, t, cj, y, [&](int r, int c, double v) { out.emplace_back(r, c, v); });
}

bool MultibodySystem::jacobian_structure(std::vector<int>& rows, std::vector<int>& columns) {
  rows.clear();
  columns.clear();
  visit_jacobian(work_, 0.0, 0.0, nullptr, [&](int r, int c, double) {
    rows.push_back(r);
    columns.push_back(c);
  });
  return true;
}

void MultibodySystem::jacobian_values(double t, double cj, const double* y, const double* /*yp*/,
                                      double* values) {
  std::size_t k = 0;
  visit_jacobian(work_, t, cj, y, [&](int, int, double v) { values[k++] = v; });
}

void MultibodySystem::jacobian_zero_runs(std::vector<std::pair<int, int>>& runs) const {
  runs.clear();
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const int begin = jacobian_offsets_[e], end = jacobian_offsets_[e + 1];
    if (work_.differentiated[e] || begin == end) continue;
    if (!runs.empty() && runs.back().second == begin) {
      runs.back().second = end;
    } else {
      runs.emplace_back(begin, end);
    }
  }
}

bool MultibodySystem::jacobian_cj_coefficients(double* coefficients) {
  // dF/dy' = [[I, 0], [0, M]]: the entries visit_jacobian writes as cj and cj m.
  std::size_t k = 0;
  visit_jacobian(work_, 0.0, 1.0, nullptr,
                 [&](int r, int c, double v) { coefficients[k++] = r == c ? v : 0.0; });
  return true;
}

int MultibodySystem::jacobian_capacity() const {
  return 3 * free_count_ + 72 * static_cast<int>(elements_.size());
}

void MultibodySystem::differential_ids(double* id) const {
  for (int i = 0; i < 2 * free_count_; ++i) id[i] = 1.0;
}

void MultibodySystem::list_watched() {
  pool_.elements.clear();
  pool_.bodies.clear();
  pool_.slot_owner.assign(pool_.total, -1);
  std::vector<char> listed(bodies_.size(), 0);
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    if (elements_[e]->root_count() > 0 && pool_.offset[e] >= 0) {
      pool_.elements.push_back(static_cast<int>(e));
      for (const int b : {elements_[e]->body_a(), elements_[e]->body_b()}) {
        if (b >= 0 && !listed[b]) pool_.bodies.push_back(b);
        if (b >= 0) listed[b] = 1;
      }
      std::fill_n(pool_.slot_owner.begin() + pool_.offset[e], elements_[e]->root_count(),
                  static_cast<int>(e));
    }
  }
}

bool MultibodySystem::rereference(MultibodyWorkspace& w, std::size_t b, double angle) const {
  // Teeth turn at most about 1/64 rad in ten steps (a tooth on the crank at 2000 r/min),
  // so the library is called rarely.
  if (std::abs(angle - w.reference_angle[b]) <= planar::kTurnSeriesAngle) return false;
  // Beyond the series (or no reference yet: NaN): the library's value, the new reference.
  w.reference_angle[b] = angle;
  w.reference_cos[b] = std::cos(angle);
  w.reference_sin[b] = std::sin(angle);
  return true;
}

void MultibodySystem::rotate_body(MultibodyWorkspace& w, std::size_t b, double angle) const {
  if (rereference(w, b, angle)) {
    w.rotation_flat[2 * b] = w.reference_cos[b];
    w.rotation_flat[2 * b + 1] = w.reference_sin[b];
    return;
  }
  const planar::Rotation<double> r =
      planar::turned_by({w.reference_cos[b], w.reference_sin[b]}, angle - w.reference_angle[b]);
  w.rotation_flat[2 * b] = r.c;
  w.rotation_flat[2 * b + 1] = r.s;
}

void MultibodySystem::rotate_bodies(MultibodyWorkspace& w) const {
  const std::size_t count = w.angles.size();
  // New references where the series would not do, then the series for all (from a
  // reference just set, d = 0: its exact cosine and sine).
  for (std::size_t b = 0; b < count; ++b) rereference(w, b, w.angles[b]);
  const double* angle = w.angles.data();
  const double* a0 = w.reference_angle.data();
  const double* c0 = w.reference_cos.data();
  const double* s0 = w.reference_sin.data();
  double* cs = w.rotation_flat.data();
  for (std::size_t b = 0; b < count; ++b) {
    const planar::Rotation<double> r = planar::turned_by({c0[b], s0[b]}, angle[b] - a0[b]);
    cs[2 * b] = r.c;
    cs[2 * b + 1] = r.s;
  }
}

void MultibodySystem::roots(double t, const double* y, const double* /*yp*/, double* g) {
  double z[kElementInputs];
  // Free pool slots (and the unused ends of blocks) hold a constant positive value.
  std::fill(g + pool_.fixed, g + pool_.total, 1.0);
  // The rotation of each body of a watched element once.
  update_prescribed(work_, t);
  for (const int b : pool_.bodies) {
    const int i = index_[3 * b + 2];
    rotate_body(work_, b, i >= 0 ? y[i] : work_.prescribed_state[6 * b + 2]);
  }
  for (const int e : pool_.elements) {
    gather_coordinates(work_, e, t, y, z);
    rotations_of(work_, static_cast<int>(e), z);
    elements_[e]->roots(t, z, g + pool_.offset[e]);
  }
}

void MultibodySystem::roots_of(double t, const double* y, const double* /*yp*/,
                               const std::vector<int>& slots, double* g) {
  double z[kElementInputs];
  int last = -1;  // an element's slots are adjacent: evaluate it once for all of them
  for (const int slot : slots) {
    const int e = pool_.slot_owner[slot];
    if (e < 0 || e == last) continue;
    last = e;
    gather(work_, e, t, y, z);
    elements_[e]->roots(t, z, g + pool_.offset[e]);
  }
}

void MultibodySystem::roots_after_event(double t, const double* y, const double* /*yp*/,
                                        const int* found, double* g) {
  // An event changes the modes of the elements with a root found only (handle_event), and
  // an element's roots depend on its own modes alone.
  double z[kElementInputs];
  for (const int e : pool_.elements) {
    const int* mine = found + pool_.offset[e];
    if (std::none_of(mine, mine + elements_[e]->root_count(), [](int f) { return f != 0; })) {
      continue;
    }
    gather(work_, e, t, y, z);
    elements_[e]->roots(t, z, g + pool_.offset[e]);
  }
}

void MultibodySystem::root_directions(int* direction) const {
  std::fill(direction + pool_.fixed, direction + pool_.total, 0);
  for (const int e : pool_.elements) elements_[e]->root_directions(direction + pool_.offset[e]);
}

bool MultibodySystem::handle_event(double t, const int* found, double* y, double* /*yp*/) {
  // Only the modes change: the state is continuous across an event. A re-initialisation
  // restarts IDA on the new (smooth) force law.
  bool changed = false, flags_changed = false;
  double z[kElementInputs];
  for (const int e : pool_.elements) {
    const int count = elements_[e]->root_count();
    const int* mine = found + pool_.offset[e];
    bool any = false;
    for (int i = 0; i < count; ++i) any |= mine[i] != 0;
    if (!any) continue;
    gather(work_, e, t, y, z);
    changed |= elements_[e]->update_modes(t, mine, z);
    if (onset_listener_) {
      constexpr int kCapacity = 8;
      ContactOnset onsets[kCapacity];
      const int onset_count = elements_[e]->last_onsets(onsets, kCapacity);
      for (int k = 0; k < onset_count; ++k) onset_listener_(t, e, onsets[k]);
    }
    const char dormant = elements_[e]->dormant() ? 1 : 0;
    flags_changed |= dormant != dormant_[e];
    dormant_[e] = dormant;
  }
  if (flags_changed) list_awake();
  return changed;
}

void MultibodySystem::list_awake() {
  awake_.clear();
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    if (!dormant_[e]) awake_.push_back(static_cast<int>(e));
  }
}

void MultibodySystem::initialise_modes(double t, const double* y) {
  double z[kElementInputs];
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    if (elements_[e]->root_count() == 0) continue;
    gather(work_, static_cast<int>(e), t, y, z);
    elements_[e]->initialise_modes(t, z);
    dormant_[e] = elements_[e]->dormant();
  }
  list_awake();
  if (pool_.block_size == 0) return;  // every root watched all the time
  // Watch afresh: the roots of the elements near their partners now.
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    if (elements_[e]->root_count() > 0 && elements_[e]->windowed_roots()) pool_.offset[e] = -1;
  }
  pool_.free_blocks.clear();
  pool_.watched = 0;
  pool_.total = pool_.fixed;
  assign_roots(t, y, 0.0, false);
  list_watched();
}

double MultibodySystem::kinetic_energy(double t, const double* y) {
  double energy = 0.0;
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    double q[3], u[3];
    body_state(static_cast<int>(b), t, y, q, u);
    energy += 0.5 * bodies_[b].mass_kg * (u[0] * u[0] + u[1] * u[1]) +
              0.5 * bodies_[b].inertia_kg_m2 * u[2] * u[2];
  }
  return energy;
}

double MultibodySystem::potential_energy(double t, const double* y) {
  double energy = 0.0;
  double z[kElementInputs];
  // (A dormant element has no force and stores no energy: a contact out of touch.)
  for (const int e : awake_) {
    gather(work_, e, t, y, z);
    energy += elements_[e]->potential_energy(z);
  }
  return energy;
}

std::vector<double> MultibodySystem::consistent_derivatives(double t, const double* y) {
  const int n = free_count_;
  std::vector<double> yp(2 * n);
  generalized_forces(t, y, yp.data() + n);
  for (int i = 0; i < n; ++i) {
    yp[i] = y[n + i];
    yp[n + i] /= mass_[i];
  }
  return yp;
}

void MultibodySystem::generalized_forces(double t, const double* y, double* f_total) {
  MultibodyWorkspace& w = work_;
  std::fill(w.force_sums.begin(), w.force_sums.end(), 0.0);
  update_prescribed(w, t);
  const int n2 = 2 * free_count_;
  std::copy(y, y + n2, w.flat.begin());
  std::copy(w.prescribed_state.begin(), w.prescribed_state.end(), w.flat.begin() + n2);
  // Every body's rotation once (each tooth's joints and contacts share it).
  for (std::size_t b = 0; b < angle_flat_.size(); ++b) w.angles[b] = w.flat[angle_flat_[b]];
  rotate_bodies(w);
  double z[kElementInputs];
  double f[6];
  for (const int e : awake_) {
    const std::array<int, 12>& from = flat_map_[e];
    for (int j = 0; j < 12; ++j) z[j] = w.flat[from[j]];
    rotations_of(w, static_cast<int>(e), z);
    if (elements_[e]->inert(z)) continue;
    elements_[e]->forces(t, z, f);
    const std::array<int, 6>& to = force_map_[e];
    for (int o = 0; o < 6; ++o) w.force_sums[to[o]] += f[o];
  }
  std::copy(w.force_sums.begin(), w.force_sums.begin() + free_count_, f_total);
}

}  // namespace beltcore
