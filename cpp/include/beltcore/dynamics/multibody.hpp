#pragma once
/// A planar multibody system of rigid bodies and force elements as an IDA residual DAE.
///
/// Each body has three coordinates (x, y, theta) of its centre of mass; each coordinate
/// is either free (a state) or prescribed by a function of time (a ground, a pulley on a
/// fixed axle, a speed-driven pulley). With n free coordinates the unknowns are
/// y = [q (n), u (n)] and the residual is
///     F = [ q' - u ;  M u' - f(t, q, u) ],   M = diag(mass or inertia),
/// all equations differential. Force elements act on one or two bodies; each evaluates
/// its generalized forces templated on the scalar, and the Jacobian
/// dF/dy + cj dF/dy' is assembled from per-element exact derivatives (forward-mode
/// automatic differentiation, Eigen::AutoDiffScalar), never by finite differences.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "beltcore/dynamics/planar.hpp"
#include "beltcore/integrator/dae_system.hpp"
#include "beltcore/spec/model_spec.hpp"  // kMaxStepLimit

namespace beltcore {

/// Derivative carrier for one element: 12 = coordinates and velocities of two bodies.
using ElementAd = Eigen::AutoDiffScalar<Eigen::Matrix<double, 12, 1>>;

/// A coordinate prescribed by a function of time: value and rate.
struct PrescribedMotion {
  std::function<double(double)> value;  ///< s -> m or rad
  std::function<double(double)> rate;   ///< s -> m/s or rad/s
  /// A constant coordinate.
  static PrescribedMotion constant(double value);
};

/// One rigid body. `prescribed[k]` empty means coordinate k is free.
struct Body {
  std::string name;
  double mass_kg = 0.0;
  double inertia_kg_m2 = 0.0;  ///< about the centre of mass
  PrescribedMotion prescribed[3];
  bool is_free(int k) const { return !prescribed[k].value; }
};

/// Number of an element's inputs as values: z = [q_a (3), u_a (3), q_b (3), u_b (3),
/// cos theta_a, sin theta_a, cos theta_b, sin theta_b]. The system computes each body's
/// cosine and sine once per state, not once per element. With derivatives (ElementAd)
/// the inputs are the first 12 and the rotations are computed from them.
inline constexpr int kElementInputs = 16;

/// Fills z[12..15] from the angles z[2] and z[8] (for inputs gathered by hand).
inline void fill_input_rotations(double* z) {
  z[12] = std::cos(z[2]);
  z[13] = std::sin(z[2]);
  z[14] = std::cos(z[8]);
  z[15] = std::sin(z[8]);
}

/// The rotation of body a (side 0) or b (side 1) from an element's inputs.
template <typename S>
planar::Rotation<S> input_rotation(const S* z, int side) {
  if constexpr (std::is_same_v<S, double>) {
    return {z[12 + 2 * side], z[13 + 2 * side]};
  } else {
    return planar::rotation(z[2 + 6 * side]);
  }
}

/// A contact point coming into contact at an event.
struct ContactOnset {
  int point = 0;               ///< its index in the element
  double speed_m_per_s = 0.0;  ///< closing speed, -dgap/dt (>= 0)
  /// No other point of the element was in contact before: the bodies strike after being
  /// clear of each other (an engagement, or a rebound's return), rather than a further
  /// point touching while they already are.
  bool strike = false;
};

/// A force element on one or two bodies (b may be -1 for an element on body a only).
/// Inputs z (kElementInputs values, or 12 with derivatives); outputs f = [f_a (3), f_b (3)]:
/// generalized forces (N, N, N m) on each body.
class ForceElement {
 public:
  ForceElement(int body_a, int body_b) : body_a_(body_a), body_b_(body_b) {}
  virtual ~ForceElement() = default;
  int body_a() const { return body_a_; }
  int body_b() const { return body_b_; }
  /// Generalized forces for values.
  virtual void forces(double t, const double* z, double* f) const = 0;
  /// The same with derivatives.
  virtual void forces(double t, const ElementAd* z, ElementAd* f) const = 0;
  /// The element's Jacobian structure as bit masks: bit o of jacobian_outputs() for each
  /// force f[o] (0..5) that can be non-zero, bit j of jacobian_inputs() for each input z[j]
  /// (0..11) the forces depend on. The other derivatives are zero at every state and
  /// are left out of the Jacobian. Default: all.
  virtual unsigned jacobian_outputs() const { return 0x3Fu; }
  virtual unsigned jacobian_inputs() const { return 0xFFFu; }
  /// True when the element certainly exerts no force at inputs z (coordinates only: it
  /// reads no rotation z[12..15]) in its current modes
  /// (its Jacobian block is then zero and is not differentiated).
  virtual bool inert(const double* /*z*/) const { return false; }
  /// True when the element exerts no force whatever the state, in its current modes (a
  /// contact with no point in contact) and stores no energy: its inputs need not even be
  /// gathered.
  virtual bool dormant() const { return false; }
  /// Potential energy stored in the element, J (0 for non-conservative elements).
  virtual double potential_energy(const double* /*z*/) const { return 0.0; }
  /// Power dissipated by the element at this state, W (>= 0 for passive elements).
  virtual double dissipated_power(double /*t*/, const double* /*z*/) const { return 0.0; }

  // Event state. An element whose force law switches (contact on/off, friction
  // saturation) keeps its current mode here, frozen between events so that the residual
  // is smooth in every interval, and reports root functions where the mode must change.

  /// Number of root functions of the element (fixed).
  virtual int root_count() const { return 0; }
  /// Root functions (root_count() values). Located crossings are passed to update_modes.
  virtual void roots(double /*t*/, const double* /*z*/, double* /*g*/) const {}
  /// Directions to report (root_count() values): -1 falling, +1 rising, 0 both.
  virtual void root_directions(int* direction) const {
    for (int i = 0; i < root_count(); ++i) direction[i] = 0;
  }
  /// Whether the element's roots are watched only while watch_roots says so (a contact
  /// far from its partner has nothing to report). Default: always watched.
  virtual bool windowed_roots() const { return false; }
  /// For a windowed element: whether any of its roots could change sign within
  /// `horizon_s` of this state (coordinates z[0..11] only). While false, its roots must
  /// all be positive.
  virtual bool watch_roots(const double* /*z*/, double /*horizon_s*/) const { return true; }
  /// Sets the modes from the state (at the start of a run).
  virtual void initialise_modes(double /*t*/, const double* /*z*/) {}
  /// Updates the modes after root crossings; found[i] is +1 / -1 for a rising / falling
  /// crossing of root i, 0 otherwise. Returns true if the force jumped (the integrator
  /// must restart); a change that keeps the force continuous returns false.
  virtual bool update_modes(double /*t*/, const int* /*found*/, const double* /*z*/) {
    return false;
  }
  /// The contact points that came into contact at the last update_modes (into out);
  /// returns their number, at most `capacity`. Default: none.
  virtual int last_onsets(ContactOnset* /*out*/, int /*capacity*/) const { return 0; }

 private:
  int body_a_;
  int body_b_;
};

/// Implements both `forces` overloads from one template `compute<S>(t, z, f)`.
template <typename Derived>
class ForceElementT : public ForceElement {
 public:
  using ForceElement::ForceElement;
  void forces(double t, const double* z, double* f) const final {
    static_cast<const Derived*>(this)->compute(t, z, f);
  }
  void forces(double t, const ElementAd* z, ElementAd* f) const final {
    static_cast<const Derived*>(this)->compute(t, z, f);
  }
};

/// Longest time between two refreshes of the watched roots, s (MultibodySystem): the
/// spec's longest step (kMaxStepLimit), so that no step carries a contact unwatched.
inline constexpr double kRootRefreshInterval = kMaxStepLimit;

/// What a MultibodySystem's evaluations write as they go, kept apart from the system's
/// constant data (as MuJoCo keeps mjData beside mjModel): the prescribed coordinates at the
/// last time asked, generalized_forces' gathered inputs and force sums, each body's cosine
/// and sine with the reference they were turned from, and which elements the last Jacobian
/// differentiated. The system's const helpers write only a workspace passed to them.
struct MultibodyWorkspace {
  // The prescribed coordinates and rates at prescribed_time: 6 per body (q then u, zero
  // where free) and a trailing 0.0 (the missing body b of an element).
  std::vector<double> prescribed_state;
  double prescribed_time = 0.0;
  bool prescribed_valid = false;
  // generalized_forces' inputs in one array, y (2 n) then prescribed_state, and its sums
  // (n + 1: a last, discarded entry for forces on prescribed coordinates).
  std::vector<double> flat;
  std::vector<double> force_sums;
  // The cosine and sine of each body's angle (then of 0, for a missing body b), and the
  // reference each was turned from: the angle, cosine and sine the math library last gave
  // (per body); angles: every body's angle for a pass over all of them.
  std::vector<double> rotation_flat;
  std::vector<double> reference_angle, reference_cos, reference_sin, angles;
  // (elements) whether the last Jacobian with a state differentiated each element (a block
  // not differentiated is zero).
  std::vector<char> differentiated;
};

/// The assembled system. Bodies and elements are fixed after construction (frozen
/// model); the state lives in the integrator's vectors, the evaluations' scratch in a
/// MultibodyWorkspace, the modes in the elements and the watched roots' pool here.
class MultibodySystem : public DaeSystem {
 public:
  MultibodySystem(std::vector<Body> bodies, std::vector<std::unique_ptr<ForceElement>> elements);

  int size() const override { return 2 * free_count_; }
  ResidualStatus residual(double t, const double* y, const double* yp, double* r) override;
  void jacobian(double t, double cj, const double* y, const double* yp,
                std::vector<Eigen::Triplet<double>>& out) override;
  int jacobian_capacity() const override;
  bool jacobian_structure(std::vector<int>& rows, std::vector<int>& columns) override;
  void jacobian_values(double t, double cj, const double* y, const double* yp,
                       double* values) override;
  void jacobian_zero_runs(std::vector<std::pair<int, int>>& runs) const override;
  bool jacobian_cj_coefficients(double* coefficients) override;
  void differential_ids(double* id) const override;
  int root_count() const override { return pool_.total; }
  void roots(double t, const double* y, const double* yp, double* g) override;
  void roots_of(double t, const double* y, const double* yp, const std::vector<int>& slots,
                double* g) override;
  void roots_after_event(double t, const double* y, const double* yp, const int* found,
                         double* g) override;
  bool roots_use_derivatives() const override { return false; }
  void root_directions(int* direction) const override;
  bool handle_event(double t, const int* found, double* y, double* yp) override;
  double root_refresh_interval_s() const override { return root_refresh_interval_s_; }
  /// Watches the roots of the elements that need it (a pool of slots, each windowed
  /// element taking a block of it while watched); grows the pool when it is full.
  RootChange refresh_roots(double t, const double* y, double horizon_s) override;
  /// Watched windowed elements, for diagnostics.
  int watched_count() const { return pool_.watched; }
  /// Watches every root all the time (no pool, no refreshes): the reference the
  /// windowed roots must reproduce.
  void watch_all_roots();

  /// Sets every element's modes from the state y at time t (call before integrating),
  /// and which roots are watched (root_count() is valid from here on).
  void initialise_modes(double t, const double* y);
  /// Called at every event for each contact point of an element that came into contact.
  using OnsetListener = std::function<void(double t, int element, const ContactOnset& onset)>;
  /// Sets (or, empty, clears) the listener of contact onsets.
  void set_onset_listener(OnsetListener listener) { onset_listener_ = std::move(listener); }
  /// The elements (for reading forces and modes in outputs).
  const std::vector<std::unique_ptr<ForceElement>>& elements() const { return elements_; }
  /// Gathers the element's inputs z (kElementInputs) for state y at time t.
  void element_inputs(int element, double t, const double* y, double* z) {
    gather(work_, element, t, y, z);
  }

  /// Number of free coordinates n.
  int free_count() const { return free_count_; }
  /// Index of body b's coordinate k among the free ones, or -1 if prescribed.
  int free_index(int body, int k) const { return index_[3 * body + k]; }
  const std::vector<Body>& bodies() const { return bodies_; }

  /// Coordinates and velocities of body b at time t for the state y (3 each).
  void body_state(int body, double t, const double* y, double* q, double* u);

  /// Kinetic energy of the free motion, J.
  double kinetic_energy(double t, const double* y);
  /// Potential energy in the elements, J.
  double potential_energy(double t, const double* y);
  /// Derivatives consistent with state y at time t: y' = [u ; M^-1 f(t, q, u)] (2 n),
  /// with the elements' current modes.
  std::vector<double> consistent_derivatives(double t, const double* y);
  /// The elements not dormant under the current modes, in order.
  const std::vector<int>& awake_elements() const { return awake_; }
  /// Total generalized force on every free coordinate (length n), for diagnostics.
  void generalized_forces(double t, const double* y, double* f);

 private:
  // The helpers below are const: they read the system's constant data and write only the
  // workspace w they are given (work_, from the non-const methods).
  void gather(MultibodyWorkspace& w, int element, double t, const double* y, double* z) const;
  // The first 12 inputs only (for inert() and watch_roots(), which read no rotation).
  void gather_coordinates(MultibodyWorkspace& w, int element, double t, const double* y,
                          double* z) const;
  RootChange refresh_roots(double t, const double* y, double horizon_s, bool check);
  // refresh_roots' work: (re)assigns pool blocks to the elements to watch.
  RootChange assign_roots(double t, const double* y, double horizon_s, bool check);
  // Lists the elements whose roots are watched now (after any change of pool_.offset).
  void list_watched();
  // Visits the Jacobian entries in their fixed order: sink(row, column, value). With
  // y == nullptr only the structure is wanted (values 0).
  template <typename Sink>
  void visit_jacobian(MultibodyWorkspace& w, double t, double cj, const double* y,
                      Sink&& sink) const;

  std::vector<Body> bodies_;
  std::vector<std::unique_ptr<ForceElement>> elements_;
  std::vector<int> index_;    // (3 x bodies) free index or -1
  std::vector<double> mass_;  // (n) mass or inertia of each free coordinate
  // The roots' slots: the fixed elements' first, then a pool of blocks that the windowed
  // elements take while watched (refresh_roots). Unlike the constant data above, it
  // changes during a run, with the elements' modes.
  struct RootPool {
    std::vector<int> offset;       // (elements) first root of each element, -1 unwatched
    std::vector<int> free_blocks;  // offsets of the pool's free blocks
    std::vector<int> elements;     // elements with roots in slots now, in order
    std::vector<int> bodies;       // their bodies, each once
    std::vector<int> slot_owner;   // (total) element of each slot, -1 free
    int fixed = 0;                 // slots of the fixed elements
    int block_size = 0;            // slots of a block (0: no windowed element)
    int watched = 0;               // windowed elements watched now
    int total = 0;                 // slots in all: root_count()
  };
  RootPool pool_;
  double root_refresh_interval_s_ = 0.0;
  // The prescribed coordinates and rates at t into w (once per time asked).
  void update_prescribed(MultibodyWorkspace& w, double t) const {
    if (!w.prescribed_valid || t != w.prescribed_time) evaluate_prescribed(w, t);
  }
  void evaluate_prescribed(MultibodyWorkspace& w, double t) const;
  std::vector<int> prescribed_;  // 3 b + k of every prescribed coordinate
  // Where each element's 12 inputs come from: >= 0 an index into y, < 0 the entry
  // -1 - value of the workspace's prescribed_state.
  std::vector<std::array<int, 12>> gather_map_;
  // Each element's inputs as places in the workspace's flat array (y, then the prescribed
  // state): a gather without a branch per input.
  std::vector<std::array<int, 12>> flat_map_;
  // Where each of an element's 6 forces adds in generalized_forces' sums: the free
  // coordinate, or n (a last, discarded entry) for a prescribed one or a missing body.
  std::vector<std::array<int, 6>> force_map_;
  // The rotations of generalized_forces (every body) and roots (the watched elements'
  // bodies): the place of each body's angle in the flat array; each element's two bodies'
  // places in the workspace's rotation_flat.
  std::vector<int> angle_flat_;
  std::vector<std::array<int, 2>> rotation_map_;
  // Body b's cosine and sine at `angle` into w.rotation_flat, from the reference kept for
  // it, rotated by the difference's power series while that stays small.
  void rotate_body(MultibodyWorkspace& w, std::size_t b, double angle) const;
  // A new reference for body b at `angle` if the series would not reach it; true if so.
  bool rereference(MultibodyWorkspace& w, std::size_t b, double angle) const;
  // The same for every body, at the angles in w.angles (per body).
  void rotate_bodies(MultibodyWorkspace& w) const;
  // An element's z[12..15] from w.rotation_flat (filled for its bodies).
  void rotations_of(const MultibodyWorkspace& w, int element, double* z) const {
    const std::array<int, 2>& at = rotation_map_[element];
    z[12] = w.rotation_flat[at[0]];
    z[13] = w.rotation_flat[at[0] + 1];
    z[14] = w.rotation_flat[at[1]];
    z[15] = w.rotation_flat[at[1] + 1];
  }
  // Each element's block of the Jacobian: the forces (0..5) on free coordinates and the
  // inputs (0..11) that are free; visit_jacobian's order, rows outer.
  struct JacobianBlock {
    std::array<int, 6> rows{};
    std::array<int, 12> columns{};
    int row_count = 0, column_count = 0;
  };
  std::vector<JacobianBlock> jacobian_blocks_;
  // Where each element's block starts in the entries (elements + 1).
  std::vector<int> jacobian_offsets_;
  // Each element's dormant(), kept where modes change (construction, initialise_modes,
  // handle_event): the force loops skip dormant elements without asking each of them;
  // the others in order (awake_), listed again when a flag changes.
  std::vector<char> dormant_;
  OnsetListener onset_listener_;
  std::vector<int> awake_;
  void list_awake();
  int free_count_ = 0;
  MultibodyWorkspace work_;  // the evaluations' scratch
};

}  // namespace beltcore
