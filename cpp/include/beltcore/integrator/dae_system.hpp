#pragma once
/// The interface between a model and the IDA integrator: a residual-form DAE
/// F(t, y, y') = 0 with a sparse analytic Jacobian, root functions for events, and an
/// event handler that may change the active set and the state.
///
/// Callbacks may throw: the integrator catches inside the SUNDIALS callback, returns -1 to
/// SUNDIALS and rethrows after IDASolve (docs/code-layout.md, "Conventions").

#include <Eigen/SparseCore>
#include <utility>
#include <vector>

namespace beltcore {

/// Result code of a residual evaluation, as IDA reads it.
enum class ResidualStatus {
  kOk = 0,           ///< residual computed
  kRecoverable = 1,  ///< e.g. a state out of the model's domain: IDA retries a smaller step
};

/// A DAE system in residual form for IDA. Sizes are fixed for the system's lifetime;
/// what changes at events (which contacts are active) lives inside the system.
class DaeSystem {
 public:
  virtual ~DaeSystem() = default;

  /// Number of unknowns n (length of y and y').
  virtual int size() const = 0;

  /// Residual r = F(t, y, y'), each of length n. May throw for fatal errors.
  virtual ResidualStatus residual(double t, const double* y, const double* yp, double* r) = 0;

  /// Iteration matrix J = dF/dy + cj dF/dy' as triplets (row, column, value), duplicates
  /// summed. `out` arrives empty. The pattern may differ between calls.
  virtual void jacobian(double t, double cj, const double* y, const double* yp,
                        std::vector<Eigen::Triplet<double>>& out) = 0;

  /// Upper bound on the number of distinct non-zeros of the Jacobian (for allocation).
  virtual int jacobian_capacity() const = 0;

  /// Fast path for a Jacobian whose pattern never changes: the entries (row, column) in
  /// a fixed order, duplicates allowed (they are summed). Returns false (the default)
  /// when the pattern may change between calls; then `jacobian` is used.
  virtual bool jacobian_structure(std::vector<int>& /*rows*/, std::vector<int>& /*columns*/) {
    return false;
  }
  /// With a fixed structure: the values of its entries, in its order (as many values).
  virtual void jacobian_values(double /*t*/, double /*cj*/, const double* /*y*/,
                               const double* /*yp*/, double* /*values*/) {}

  /// With a fixed structure: the runs [begin, end) of entries, ascending and disjoint, that
  /// the last jacobian_values call wrote as zeros because a whole block of them is zero
  /// at that state (an element exerting no force): the integrator need not add them.
  /// Default: none.
  virtual void jacobian_zero_runs(std::vector<std::pair<int, int>>& runs) const { runs.clear(); }

  /// With a fixed structure: whether dF/dy' is constant; if so writes it (the
  /// coefficients of cj) into `coefficients`, in the fixed order. The integrator may then
  /// refresh the iteration matrix for a new cj from the dF/dy it last evaluated
  /// (jacobian_values at cj = 0). Default: false.
  virtual bool jacobian_cj_coefficients(double* /*coefficients*/) { return false; }

  /// Writes 1.0 for differential and 0.0 for algebraic components (length n), as IDASetId.
  virtual void differential_ids(double* id) const = 0;

  /// Number of root functions (fixed between refresh_roots calls that return kResized; an
  /// inactive one should keep a constant sign).
  virtual int root_count() const { return 0; }

  /// Root functions g (length root_count()). Events are located where one changes sign.
  virtual void roots(double /*t*/, const double* /*y*/, const double* /*yp*/, double* /*g*/) {}
  /// The root functions of the listed slots (ascending) only, each into its place in g
  /// (length root_count()); the other entries may be left as they are. The integrator
  /// locates a crossing on these alone. Default: all of them (roots()).
  virtual void roots_of(double t, const double* y, const double* yp,
                        const std::vector<int>& /*slots*/, double* g) {
    roots(t, y, yp, g);
  }

  /// The root functions after handle_event at (t, y, y'), into g, which holds them at the
  /// same state under the modes before the event (found as handle_event had it). Default:
  /// all of them afresh (roots()); a system may update only those the event changed.
  virtual void roots_after_event(double t, const double* y, const double* yp, const int* /*found*/,
                                 double* g) {
    roots(t, y, yp, g);
  }

  /// Whether the root functions read y' (the integrator interpolates it for them only if
  /// so). Default: true.
  virtual bool roots_use_derivatives() const { return true; }
  /// Direction of each root to report (length root_count()): +1 rising only, -1 falling
  /// only, 0 both. Default: both.
  virtual void root_directions(int* direction) const {
    for (int i = 0; i < root_count(); ++i) direction[i] = 0;
  }

  /// What refresh_roots changed.
  enum class RootChange { kNone, kReassigned, kResized };

  /// Interval (s) at which the integrator calls refresh_roots, at most; 0 (default): the
  /// root functions are fixed and refresh_roots is never called.
  virtual double root_refresh_interval_s() const { return 0.0; }

  /// Called by the integrator at most root_refresh_interval_s() apart with the state y at
  /// t, before it checks the roots over the next interval (not after events: an event
  /// changes the modes of watched elements only). A system may
  /// watch only the root functions that can change sign within `horizon_s` of t, keeping every
  /// unwatched slot at a constant sign: kReassigned if slots changed meaning (the directions must
  /// be set again), kResized if root_count() changed.
  virtual RootChange refresh_roots(double /*t*/, const double* /*y*/, double /*horizon_s*/) {
    return RootChange::kNone;
  }

  /// Called at a located event time t with found[i] = +1 / -1 for roots that crossed
  /// rising / falling (0 for the others). May update the active set and y, y' in place.
  /// Returns true when the integrator must be re-initialised (IDAReInit) at t.
  virtual bool handle_event(double /*t*/, const int* /*found*/, double* /*y*/, double* /*yp*/) {
    return false;
  }
};

}  // namespace beltcore
