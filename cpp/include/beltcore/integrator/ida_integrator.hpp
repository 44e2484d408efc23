#pragma once
/// SUNDIALS IDA driver: variable-order BDF on a DaeSystem with a sparse direct linear
/// solver (KLU), events with re-initialisation, and output on an exact uniform grid
/// t_k = t_first + k dt (computed from k, never accumulated) by IDA's dense output.
/// IDA takes one step at a time (IDA_ONE_STEP); the driver checks each step's interval
/// for sign changes of the system's roots and locates the first crossing on IDA's
/// interpolant (Illinois, on the roots that crossed alone), in place of IDA's own root
/// finding.

#include <functional>
#include <string>
#include <vector>

#include "beltcore/integrator/dae_system.hpp"

namespace beltcore {

/// Integrator settings (SI).
struct IntegratorOptions {
  double relative_tolerance = 1e-6;  ///< IDA rtol
  double absolute_tolerance = 1e-9;  ///< IDA atol, applied to every component
  /// Per-component absolute tolerances (length n); overrides absolute_tolerance if set.
  std::vector<double> absolute_tolerances;
  double max_step_s = 0.0;      ///< 0: no limit
  double initial_step_s = 0.0;  ///< 0: IDA chooses
  /// IDA steps between two output times, at most: this many, plus max_steps_per_max_step
  /// for each longest step (max_step_s, else the root refresh interval, else dt) the
  /// interval spans, so that the limit follows the simulated time (a settle of many
  /// revolutions before the first sample is one interval).
  long max_steps_per_sample = 100000;
  /// See max_steps_per_sample. The paper's layout 3 at 2000 r/min takes about 9 steps per
  /// 50 us longest step; 1000 leaves a margin of 100 for harder drives and still stops an
  /// integration whose steps stay 1000 times shorter than the longest.
  long max_steps_per_max_step = 1000;
  int max_order = 5;  ///< BDF order limit, 1..5
  /// Relative change of cj up to which IDA keeps the iteration matrix (0.25: IDA's own)
  double jacobian_cj_change = 0.25;
  /// The step is kept unless the error estimate allows one at least this many times
  /// longer (IDASetEtaFixedStepBounds(1, this); 2: IDA's own rule).
  double min_step_growth = 2.0;
  /// A setup for a new cj alone (within an IDA life, no Newton failure since) refreshes the
  /// iteration matrix dF/dy + cj dF/dy' from the last dF/dy, where dF/dy' is constant.
  bool reuse_jacobian = true;
  /// Factorise an iteration matrix shaped like a chain of planar bodies by 3 x 3 blocks
  /// (src/integrator/chain_factor.hpp), with KLU for other matrices; off: KLU always.
  bool chain_factorisation = true;
  /// Compute consistent algebraic components and y' at t0 (IDACalcIC, IDA_YA_YDP_INIT)
  /// before integrating. Off: y0, y'0 must be consistent already.
  bool compute_initial_conditions = false;
};

/// What the integrator did (summed over re-initialisations).
struct IntegratorStats {
  long steps = 0;
  long residual_evaluations = 0;  ///< including those for the Jacobian, if any
  long jacobian_evaluations = 0;  ///< iteration matrices set up (IDA's count)
  long jacobian_reuses = 0;       ///< of them, refreshed for a new cj from the last dF/dy
  long chain_factorisations = 0;  ///< of them, factorised by chain blocks (the others by KLU)
  long error_test_failures = 0;
  long nonlinear_convergence_failures = 0;
  long nonlinear_iterations = 0;
  long events = 0;  ///< root returns handled
  long reinitialisations = 0;
  double last_step_s = 0.0;
  double wall_s = 0.0;
};

/// Thrown when IDA fails (negative flag), with the flag name, time and IDA's message.
class IntegrationError : public std::runtime_error {
 public:
  IntegrationError(const std::string& what, double t, int flag);
  double time;  ///< s
  int flag;     ///< IDA return flag
};

/// Observer of output samples: sample index k, time t_k, y and y' there (length n).
using SampleObserver = std::function<void(long k, double t, const double* y, const double* yp)>;
/// Called at every state the march accepts (see integrate()).
using MarchObserver = std::function<void(double t, const double* y, const double* yp)>;

/// Integrates `system` from t0 with initial y0, y'0 (length n; updated to the final state)
/// and calls `observer` at t_k = t_first + k dt, k = 0 .. samples - 1 (t_first >= t0,
/// dt > 0). `interrupted(t)`, if given, is polled after every sample and every 200
/// residual evaluations in between (so also through long stretches without samples);
/// when it returns true the run stops and IntegrationError("interrupted ...") is thrown.
/// `accepted(t, y, y')`, if given, is called at the states the march accepts between t0
/// and the last sample, in time order: t0, the end of every interval checked for roots
/// (an IDA step's end, or a sample inside the step; at a sample before `observer`), and
/// every re-initialisation's state (an event after which the system's forces jump) under
/// its new modes. For running extremes between the samples: IDA's steps follow the
/// dynamics to the tolerances, and a jump's far side is the one state not at a step's
/// end. Exceptions from the system's callbacks are rethrown unchanged.
IntegratorStats integrate(DaeSystem& system, double t0, std::vector<double>& y0,
                          std::vector<double>& yp0, double t_first, double dt, long samples,
                          const IntegratorOptions& options, const SampleObserver& observer,
                          const std::function<bool(double)>& interrupted = {},
                          const MarchObserver& accepted = {});

}  // namespace beltcore
