#include "beltcore/integrator/ida_integrator.hpp"

#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <sunnonlinsol/sunnonlinsol_newton.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "beltcore/common/error.hpp"
#include "klu_solver.hpp"
#include "serial_vector_ops.hpp"

namespace beltcore {

IntegrationError::IntegrationError(const std::string& what, double t, int flag_)
    : std::runtime_error(what), time(t), flag(flag_) {}

namespace {

// ---------------------------------------------------------------------------------------
// RAII for the SUNDIALS objects.

struct ContextDeleter {
  void operator()(SUNContext ctx) const { SUNContext_Free(&ctx); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct SolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct NewtonDeleter {
  void operator()(SUNNonlinearSolver s) const { SUNNonlinSolFree(s); }
};
struct IdaDeleter {
  void operator()(void* mem) const { IDAFree(&mem); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using SolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter>;
using NewtonPtr = std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NewtonDeleter>;
using IdaPtr = std::unique_ptr<void, IdaDeleter>;

// IDA's own messages, kept for the exception text instead of printed to stderr.
struct MessageLog {
  std::string last;
};
thread_local MessageLog* t_log = nullptr;  // the log of the run in progress on this thread

#if SUNDIALS_VERSION_MAJOR >= 7
void error_handler(int /*line*/, const char* function, const char* /*file*/, const char* message,
                   SUNErrCode /*code*/, void* user, SUNContext /*ctx*/) {
  static_cast<MessageLog*>(user)->last =
      std::string(function ? function : "") + ": " + (message ? message : "");
}
#else
void error_handler(int /*code*/, const char* /*module*/, const char* function, char* message,
                   void* user) {
  static_cast<MessageLog*>(user)->last =
      std::string(function ? function : "") + ": " + (message ? message : "");
}
#endif

std::string flag_name(int flag) {
  char* name = IDAGetReturnFlagName(flag);
  std::string text = name ? name : "unknown flag";
  std::free(name);
  return text;
}

// Throws IntegrationError for a negative SUNDIALS return value, with IDA's message.
void check(int flag, const char* call, double t) {
  if (flag < 0) {
    std::string text = std::string(call) + " failed with " + flag_name(flag) +
                       " at t = " + format_number(t) + " s";
    if (t_log != nullptr && !t_log->last.empty()) text += " (" + t_log->last + ")";
    throw IntegrationError(text, t, flag);
  }
}

template <typename T>
T* check_created(T* object, const char* what) {
  if (object == nullptr) throw IntegrationError(std::string("cannot create ") + what, 0.0, -1);
  return object;
}

// What the C callbacks see. No exception crosses a callback: it is stored here and
// rethrown after IDASolve returns.
struct CallbackData {
  DaeSystem* system = nullptr;
  std::exception_ptr error;
  const std::function<bool(double)>* interrupted = nullptr;
  long residual_calls = 0;
  bool stop = false;
  double stop_time = 0.0;
  // Varying pattern: triplets summed into compressed columns at every call.
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::SparseMatrix<double, Eigen::ColMajor, sunindextype> matrix;
  // Fixed pattern (DaeSystem::jacobian_structure): the compressed columns once, and the
  // slot of each entry in them. The matrix keeps the pattern once written (its zeroing
  // leaves it alone); its values are zeroed, then the entries added in their order
  // (those of dF/dy' first: cj_entries), but for the system's zero runs of the entries
  // last evaluated, found by the place in `ordered` of the first entry at or after each
  // entry (ordered_at, entries + 1).
  bool fixed = false, pattern_written = false;
  std::vector<sunindextype> fixed_pointers, fixed_indices, slots;
  std::vector<char> first_of_slot;           // (entries) the first entry of its slot
  std::vector<std::pair<int, int>> ordered;  // (entry, slot), but cj_entries
  std::vector<int> ordered_at;
  std::vector<std::pair<int, int>> zero_runs;
  std::vector<double> values;
  // dF/dy' constant (DaeSystem::jacobian_cj_coefficients): the matrix is dF/dy + cj dF/dy',
  // and a setup for a new cj alone reuses the dF/dy last evaluated. It is evaluated afresh
  // at the first setup of each IDA life and after any Newton convergence failure: one
  // Newton retries at once with a new matrix (counted by the Newton solver), or one that
  // fails the step (counted by IDA, which retries with a shorter step and sets up anew).
  bool cj_split = false, reuse_dfdy = false;  // reuse_dfdy: the option
  // The entries of dF/dy' (each the first of its slot) with their slot and value.
  struct CjEntry {
    int entry, slot;
    double coefficient;
  };
  std::vector<CjEntry> cj_entries;
  std::vector<double> dfdy;  // dF/dy, the fixed entries
  SUNNonlinearSolver newton = nullptr;
  void* ida = nullptr;
  long life = 0;                         // IDA lives begun (restarts)
  long dfdy_life = -1, dfdy_fails = -1;  // the life and Newton failures at dfdy
  long dfdy_reuses = 0;
};

int residual_callback(sunrealtype t, N_Vector y, N_Vector yp, N_Vector r, void* user) {
  auto* data = static_cast<CallbackData*>(user);
  try {
    // Poll for interruption now and then: an unrecoverable return stops IDASolve.
    if (data->interrupted != nullptr && *data->interrupted && ++data->residual_calls % 200 == 0 &&
        (*data->interrupted)(t)) {
      data->stop = true;
      data->stop_time = t;
      return -1;
    }
    return static_cast<int>(data->system->residual(t, N_VGetArrayPointer(y), N_VGetArrayPointer(yp),
                                                   N_VGetArrayPointer(r)));
  } catch (...) {
    data->error = std::current_exception();
    return -1;
  }
}

int jacobian_callback(sunrealtype t, sunrealtype cj, N_Vector y, N_Vector yp, N_Vector /*r*/,
                      SUNMatrix jac, void* user, N_Vector, N_Vector, N_Vector) {
  auto* data = static_cast<CallbackData*>(user);
  try {
    const auto n = static_cast<sunindextype>(data->system->size());
    sunindextype* pointers = SUNSparseMatrix_IndexPointers(jac);
    sunindextype* indices = SUNSparseMatrix_IndexValues(jac);
    sunrealtype* values = SUNSparseMatrix_Data(jac);
    if (data->fixed) {
      // Values in the system's fixed entry order, scattered into their slots: those of
      // dF/dy alone, with dF/dy' (cj_entries) added to the first entry of its slots.
      const double* entries = data->values.data();
      if (data->cj_split) {
        long newton_fails = 0, step_fails = 0;
        SUNNonlinSolGetNumConvFails(data->newton, &newton_fails);
        IDAGetNumNonlinSolvConvFails(data->ida, &step_fails);
        const long fails = newton_fails + step_fails;
        if (!data->reuse_dfdy || data->dfdy_life != data->life || data->dfdy_fails != fails) {
          data->system->jacobian_values(t, 0.0, N_VGetArrayPointer(y), N_VGetArrayPointer(yp),
                                        data->dfdy.data());
          data->system->jacobian_zero_runs(data->zero_runs);
          data->dfdy_life = data->life;
          data->dfdy_fails = fails;
        } else {
          ++data->dfdy_reuses;
        }
        entries = data->dfdy.data();
      } else {
        data->system->jacobian_values(t, cj, N_VGetArrayPointer(y), N_VGetArrayPointer(yp),
                                      data->values.data());
        data->system->jacobian_zero_runs(data->zero_runs);
      }
      if (!data->pattern_written) {
        std::copy(data->fixed_pointers.begin(), data->fixed_pointers.end(), pointers);
        std::copy(data->fixed_indices.begin(), data->fixed_indices.end(), indices);
        data->pattern_written = true;
      }
      std::fill(values, values + data->fixed_indices.size(), 0.0);
      for (const auto& c : data->cj_entries) values[c.slot] = entries[c.entry] + cj * c.coefficient;
      std::size_t next = 0;  // in ordered
      const auto add_to = [&](std::size_t end) {
        for (; next < end; ++next)
          values[data->ordered[next].second] += entries[data->ordered[next].first];
      };
      for (const auto& [begin, end] : data->zero_runs) {
        add_to(data->ordered_at[begin]);
        next = std::max<std::size_t>(next, data->ordered_at[end]);
      }
      add_to(data->ordered.size());
      return 0;
    }
    // Triplets from the system, summed into compressed columns.
    data->triplets.clear();
    data->system->jacobian(t, cj, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), data->triplets);
    data->matrix.resize(n, n);
    data->matrix.setFromTriplets(data->triplets.begin(), data->triplets.end());
    data->matrix.makeCompressed();
    const sunindextype nnz = data->matrix.nonZeros();
    // Grow the SUNDIALS matrix when the pattern outgrew it (the linear solver analyses a
    // changed pattern anew).
    if (nnz > SUNSparseMatrix_NNZ(jac)) {
      if (SUNSparseMatrix_Reallocate(jac, nnz) != 0) {
        throw IntegrationError("cannot grow the sparse Jacobian", t, -1);
      }
      pointers = SUNSparseMatrix_IndexPointers(jac);
      indices = SUNSparseMatrix_IndexValues(jac);
      values = SUNSparseMatrix_Data(jac);
    }
    std::copy(data->matrix.outerIndexPtr(), data->matrix.outerIndexPtr() + n + 1, pointers);
    std::copy(data->matrix.innerIndexPtr(), data->matrix.innerIndexPtr() + nnz, indices);
    std::copy(data->matrix.valuePtr(), data->matrix.valuePtr() + nnz, values);
    return 0;
  } catch (...) {
    data->error = std::current_exception();
    return -1;
  }
}

// Compressed columns of a fixed entry list (duplicates merged) and each entry's slot.
void compress_structure(int n, const std::vector<int>& rows, const std::vector<int>& columns,
                        CallbackData& data) {
  BELTCORE_DEMAND(rows.size() == columns.size(), "jacobian_structure: rows and columns");
  std::vector<std::size_t> order(rows.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    BELTCORE_DEMAND(rows[k] >= 0 && rows[k] < n && columns[k] >= 0 && columns[k] < n,
                    "jacobian_structure: entry out of range");
    order[k] = k;
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return columns[a] != columns[b] ? columns[a] < columns[b] : rows[a] < rows[b];
  });
  data.fixed_pointers.assign(n + 1, 0);
  data.fixed_indices.clear();
  data.slots.assign(rows.size(), 0);
  for (std::size_t m = 0; m < order.size(); ++m) {
    const std::size_t k = order[m];
    const bool repeat =
        m > 0 && rows[order[m - 1]] == rows[k] && columns[order[m - 1]] == columns[k];
    if (!repeat) {
      data.fixed_indices.push_back(rows[k]);
      ++data.fixed_pointers[columns[k] + 1];
    }
    data.slots[k] = static_cast<sunindextype>(data.fixed_indices.size()) - 1;
  }
  // The entries in their order, each slot's first marked.
  std::vector<char> seen(data.fixed_indices.size(), 0);
  data.first_of_slot.assign(rows.size(), 0);
  data.ordered.clear();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const sunindextype slot = data.slots[k];
    data.first_of_slot[k] = seen[slot] ? 0 : 1;
    seen[slot] = 1;
    data.ordered.emplace_back(static_cast<int>(k), static_cast<int>(slot));
  }
  for (int c = 0; c < n; ++c) data.fixed_pointers[c + 1] += data.fixed_pointers[c];
  data.values.assign(rows.size(), 0.0);
  data.fixed = true;
}

// Counters of one IDA life (between re-initialisations).
struct Counters {
  long steps = 0, residuals = 0, jacobians = 0, linear_residuals = 0, error_tests = 0,
       convergence = 0, iterations = 0;
};

Counters read_counters(void* mem) {
  Counters c;
  long v = 0;
  if (IDAGetNumSteps(mem, &v) == IDA_SUCCESS) c.steps = v;
  if (IDAGetNumResEvals(mem, &v) == IDA_SUCCESS) c.residuals = v;
  if (IDAGetNumJacEvals(mem, &v) == IDA_SUCCESS) c.jacobians = v;
  if (IDAGetNumLinResEvals(mem, &v) == IDA_SUCCESS) c.linear_residuals = v;
  if (IDAGetNumErrTestFails(mem, &v) == IDA_SUCCESS) c.error_tests = v;
  if (IDAGetNumNonlinSolvConvFails(mem, &v) == IDA_SUCCESS) c.convergence = v;
  if (IDAGetNumNonlinSolvIters(mem, &v) == IDA_SUCCESS) c.iterations = v;
  return c;
}

// Adds (now - since) to the totals, counter by counter.
void accumulate(IntegratorStats& stats, const Counters& now, const Counters& since) {
  stats.steps += now.steps - since.steps;
  stats.residual_evaluations +=
      (now.residuals - since.residuals) + (now.linear_residuals - since.linear_residuals);
  stats.jacobian_evaluations += now.jacobians - since.jacobians;
  stats.error_test_failures += now.error_tests - since.error_tests;
  stats.nonlinear_convergence_failures += now.convergence - since.convergence;
  stats.nonlinear_iterations += now.iterations - since.iterations;
}

// Events are located by the march, not by IDA's root finding: IDA takes one step at a time
// and every step's interval is checked for sign changes of the roots at its end; a crossing
// is located on IDA's interpolant by the Illinois method over the roots that crossed alone
// (IDA's own search evaluates every root at every iterate, over a pool of a thousand slots,
// and iterates down to 100 ulp of t), to a bracket of kEventTimeTolerance. The roots that
// crossed within the final bracket are reported together, at its end (on the crossed side
// of every one of them).
constexpr double kEventTimeTolerance = 1e-9;  // of the interval searched, and 100 ulp of t

// One run of integrate(): the SUNDIALS objects, the state where the march stands and the
// roots' bookkeeping. integrate() calls its steps in order: set_up (context, vectors, IDA,
// the Jacobian's form, the linear solver, the step limits), start (consistent initial
// conditions and the roots at t0), march_to each sample time (IDA steps, each interval
// checked for roots, events located and handled, restarts), finish (statistics and the
// final state). Members are destroyed in the reverse order of their declaration, which is
// the order the SUNDIALS objects may be freed in.
class Integration {
 public:
  Integration(DaeSystem& system, double t0, double dt, const IntegratorOptions& options,
              const std::function<bool(double)>& interrupted, const MarchObserver& accepted)
      : system_(system),
        n_(system.size()),
        t0_(t0),
        dt_(dt),
        options_(options),
        accepted_(accepted),
        t_cur_(t0),
        t_ida_(t0),
        t_end_(t0),
        last_refresh_(t0) {
    data_.system = &system;
    data_.interrupted = &interrupted;
  }
  Integration(const Integration&) = delete;
  Integration& operator=(const Integration&) = delete;

  // The SUNDIALS objects, from the initial y0, y'0 (length n).
  void set_up(const std::vector<double>& y0, const std::vector<double>& yp0) {
    create_context();
    create_state(y0, yp0);
    create_ida();
    set_up_jacobian();
    set_up_linear_solver();
    set_step_limits();
    create_march_vectors();
  }

  // Consistent initial conditions at t0 (toward the first output time t_first), the root
  // functions there, and the first accepted state.
  void start(double t_first) {
    consistent_initial_conditions(t0_, t_first > t0_ ? t_first : t0_ + dt_);
    roots_need_yp_ = system_.roots_use_derivatives();
    size_roots();
    refresh_roots_at(t0_);
    if (roots_ > 0) evaluate_roots(t0_, y_cur_.get(), yp_cur_.get(), g_lo_.data());
    accept(t0_);
  }

  // Marches to the output time tk, handling events on the way: on return the state at tk
  // is y(), yp().
  void march_to(double tk) {
    // The steps allowed per output interval follow its length (max_steps_per_sample).
    const double step_unit = max_step_ > 0.0 ? max_step_ : dt_;
    step_limit_ =
        static_cast<double>(options_.max_steps_per_sample) +
        static_cast<double>(options_.max_steps_per_max_step) * std::ceil((tk - t_cur_) / step_unit);
    steps_ = 0;
    same_time_events_ = 0;
    t_last_event_ = t_cur_;
    while (t_cur_ < tk) {
      if (refresh_ > 0.0 && t_cur_ - last_refresh_ >= refresh_) refresh_roots_at(t_cur_);
      if (t_ida_ <= t_cur_) take_step(tk);
      const double t_hi = interval_end(tk);
      find_crossings(t_hi);
      if (crossed_.empty()) {
        advance_to(t_hi);
      } else {
        handle_event(locate_event(t_hi), tk);
      }
    }
  }

  const double* y() const { return N_VGetArrayPointer(y_cur_.get()); }
  const double* yp() const { return N_VGetArrayPointer(yp_cur_.get()); }

  // The totals over every IDA life; the final state into y0, yp0.
  IntegratorStats finish(std::vector<double>& y0, std::vector<double>& yp0) {
    accumulate(stats_, read_counters(mem_.get()), since_);
    stats_.jacobian_reuses = data_.dfdy_reuses;
    stats_.chain_factorisations = klu_solver_chain_setups(solver_.get());
    sunrealtype last = 0.0;
    if (IDAGetLastStep(mem_.get(), &last) == IDA_SUCCESS) stats_.last_step_s = last;
    std::copy(y(), y() + n_, y0.begin());
    std::copy(yp(), yp() + n_, yp0.begin());
    return stats_;
  }

 private:
  // --- Set-up ---------------------------------------------------------------------------

  // The SUNDIALS context, with IDA's messages kept in log_ for the exceptions' text.
  void create_context() {
    SUNContext raw_ctx = nullptr;
#if SUNDIALS_VERSION_MAJOR >= 7
    check(SUNContext_Create(SUN_COMM_NULL, &raw_ctx), "SUNContext_Create", t0_);
#else
    check(SUNContext_Create(nullptr, &raw_ctx), "SUNContext_Create", t0_);
#endif
    ctx_.reset(raw_ctx);
    log_scope_.emplace(&log_);
#if SUNDIALS_VERSION_MAJOR >= 7
    check(SUNContext_ClearErrHandlers(ctx_.get()), "SUNContext_ClearErrHandlers", t0_);
    check(SUNContext_PushErrHandler(ctx_.get(), error_handler, &log_), "SUNContext_PushErrHandler",
          t0_);
#endif
  }

  // Compiled vector kernels with fused operations (one pass over memory for IDA's linear
  // combinations of its history in prediction and interpolation); IDA's own vectors are
  // cloned from y and inherit them.
  VectorPtr new_vector(const char* what) {
    VectorPtr v(check_created(N_VNew_Serial(n_, ctx_.get()), what));
    check(install_serial_vector_kernels(v.get()), "N_VEnableFusedOps_Serial", t0_);
    return v;
  }

  // IDA's state vectors from y0, y'0 and the differential components.
  void create_state(const std::vector<double>& y0, const std::vector<double>& yp0) {
    y_ = new_vector("state vector");
    yp_ = new_vector("derivative vector");
    id_ = new_vector("id vector");
    std::copy(y0.begin(), y0.end(), N_VGetArrayPointer(y_.get()));
    std::copy(yp0.begin(), yp0.end(), N_VGetArrayPointer(yp_.get()));
    system_.differential_ids(N_VGetArrayPointer(id_.get()));
    for (int i = 0; i < n_; ++i) has_algebraic_ |= N_VGetArrayPointer(id_.get())[i] == 0.0;
  }

  // IDA's memory on the residual, with the tolerances.
  void create_ida() {
    mem_.reset(check_created(IDACreate(ctx_.get()), "IDA memory"));
    check(IDAInit(mem_.get(), residual_callback, t0_, y_.get(), yp_.get()), "IDAInit", t0_);
    check(IDASetUserData(mem_.get(), &data_), "IDASetUserData", t0_);
#if SUNDIALS_VERSION_MAJOR < 7
    check(IDASetErrHandlerFn(mem_.get(), error_handler, &log_), "IDASetErrHandlerFn", t0_);
#endif
    if (options_.absolute_tolerances.empty()) {
      check(IDASStolerances(mem_.get(), options_.relative_tolerance, options_.absolute_tolerance),
            "IDASStolerances", t0_);
    } else {
      atol_ = new_vector("tolerance vector");
      std::copy(options_.absolute_tolerances.begin(), options_.absolute_tolerances.end(),
                N_VGetArrayPointer(atol_.get()));
      check(IDASVtolerances(mem_.get(), options_.relative_tolerance, atol_.get()),
            "IDASVtolerances", t0_);
    }
  }

  // The Jacobian's form: a fixed pattern compressed once (DaeSystem::jacobian_structure),
  // and with a constant dF/dy' the entries of dF/dy apart from those of cj dF/dy'.
  void set_up_jacobian() {
    {
      std::vector<int> rows, columns;
      if (system_.jacobian_structure(rows, columns)) compress_structure(n_, rows, columns, data_);
    }
    if (!data_.fixed) return;
    std::vector<double> coefficients(data_.values.size(), 0.0);
    data_.cj_split = system_.jacobian_cj_coefficients(coefficients.data());
    // dF/dy' on the first entries of their slots, apart; a coefficient on a slot's later
    // entry (not the case for the systems here) evaluates every setup at its cj instead.
    for (std::size_t k = 0; k < coefficients.size(); ++k) {
      if (coefficients[k] != 0.0 && !data_.first_of_slot[k]) data_.cj_split = false;
    }
    if (data_.cj_split) {
      std::vector<std::pair<int, int>> ordered;
      for (const auto& [k, slot] : data_.ordered) {
        if (coefficients[k] != 0.0) {
          data_.cj_entries.push_back({k, slot, coefficients[k]});
        } else {
          ordered.emplace_back(k, slot);
        }
      }
      data_.ordered = std::move(ordered);
      data_.dfdy.assign(data_.values.size(), 0.0);
      data_.values = {};  // (dfdy holds the entries)
    }
    data_.ordered_at.assign(data_.slots.size() + 1, 0);
    std::size_t place = 0;
    for (std::size_t k = 0; k < data_.ordered_at.size(); ++k) {
      while (place < data_.ordered.size() && data_.ordered[place].first < static_cast<int>(k)) {
        ++place;
      }
      data_.ordered_at[k] = static_cast<int>(place);
    }
    data_.reuse_dfdy = options_.reuse_jacobian;
  }

  // IDA's Newton solver (as IDA makes its own, kept to read its convergence failures), the
  // sparse matrix and the KLU (or chain) linear solver.
  void set_up_linear_solver() {
    newton_.reset(check_created(SUNNonlinSol_Newton(y_.get(), ctx_.get()), "Newton solver"));
    check(IDASetNonlinearSolver(mem_.get(), newton_.get()), "IDASetNonlinearSolver", t0_);
    data_.newton = newton_.get();
    data_.ida = mem_.get();
    const sunindextype capacity =
        data_.fixed
            ? std::max<sunindextype>(static_cast<sunindextype>(data_.fixed_indices.size()), 1)
            : std::max(system_.jacobian_capacity(), n_);
    matrix_.reset(
        check_created(SUNSparseMatrix(n_, n_, capacity, CSC_MAT, ctx_.get()), "sparse Jacobian"));
    install_sparse_matrix_kernels(matrix_.get(), data_.fixed);
    solver_.reset(
        check_created(make_klu_solver(ctx_.get(), options_.chain_factorisation), "KLU solver"));
    check(IDASetLinearSolver(mem_.get(), solver_.get(), matrix_.get()), "IDASetLinearSolver", t0_);
    check(IDASetJacFn(mem_.get(), jacobian_callback), "IDASetJacFn", t0_);
    check(IDASetId(mem_.get(), id_.get()), "IDASetId", t0_);
  }

  // The longest step, the order limit and IDA's step and matrix heuristics.
  void set_step_limits() {
    // Watched roots are refreshed at most `refresh` apart; a step is at most that long, so
    // a step checked for roots ends within `horizon` of the refresh that chose them.
    refresh_ = system_.root_refresh_interval_s();
    max_step_ = options_.max_step_s;
    if (refresh_ > 0.0) max_step_ = max_step_ > 0.0 ? std::min(max_step_, refresh_) : refresh_;
    horizon_ = refresh_ + 2.0 * max_step_;
    if (max_step_ > 0.0) check(IDASetMaxStep(mem_.get(), max_step_), "IDASetMaxStep", t0_);
    if (options_.initial_step_s > 0.0) {
      check(IDASetInitStep(mem_.get(), options_.initial_step_s), "IDASetInitStep", t0_);
    }
    check(IDASetMaxOrd(mem_.get(), options_.max_order), "IDASetMaxOrd", t0_);
    check(IDASetDeltaCjLSetup(mem_.get(), options_.jacobian_cj_change), "IDASetDeltaCjLSetup", t0_);
    check(IDASetEtaFixedStepBounds(mem_.get(), 1.0, options_.min_step_growth),
          "IDASetEtaFixedStepBounds", t0_);
  }

  // The state where the march stands (events located and handled up to t_cur_), the end of
  // the interval being checked for roots, and a point inside it while locating.
  void create_march_vectors() {
    y_cur_ = new_vector("state at the march");
    yp_cur_ = new_vector("derivative at the march");
    y_hi_ = new_vector("state at the interval end");
    yp_hi_ = new_vector("derivative at the interval end");
    y_mid_ = new_vector("state inside the interval");
    yp_mid_ = new_vector("derivative inside the interval");
    N_VScale(1.0, y_.get(), y_cur_.get());
    N_VScale(1.0, yp_.get(), yp_cur_.get());
  }

  // --- Initial conditions and restarts ----------------------------------------------------

  // An exception a callback stored, or the interruption it saw, thrown here.
  void rethrow_callback_error() {
    if (data_.stop) {
      throw IntegrationError("interrupted at t = " + format_number(data_.stop_time) + " s",
                             data_.stop_time, 0);
    }
    if (data_.error) {
      std::exception_ptr error = data_.error;
      data_.error = nullptr;
      std::rethrow_exception(error);
    }
  }

  // Consistent initial conditions, at t0 or after a re-initialisation at t (y_cur_, yp_cur_).
  void consistent_initial_conditions(double t, double toward) {
    if (!options_.compute_initial_conditions || !has_algebraic_) return;
    const double tout1 = toward > t ? toward : t + (dt_ > 0 ? dt_ : 1e-6);
    const int flag = IDACalcIC(mem_.get(), IDA_YA_YDP_INIT, tout1);
    rethrow_callback_error();
    check(flag, "IDACalcIC", t);
    check(IDAGetConsistentIC(mem_.get(), y_cur_.get(), yp_cur_.get()), "IDAGetConsistentIC", t);
  }

  // IDAReInit at t from y_cur_, yp_cur_, the counters of the life that ends added up.
  void restart(double t) {
    const Counters now = read_counters(mem_.get());
    accumulate(stats_, now, since_);
    check(IDAReInit(mem_.get(), t, y_cur_.get(), yp_cur_.get()), "IDAReInit", t);
    ++data_.life;
    since_ = read_counters(mem_.get());
    // The linear solver's counters restart at its initialisation in the next
    // IDASolve, not here (IDA's own restart at IDAReInit).
    since_.jacobians = since_.linear_residuals = 0;
    ++stats_.reinitialisations;
  }

  // --- Roots ------------------------------------------------------------------------------

  // Roots: evaluated by the system's callbacks outside IDA (any exception propagates).
  void evaluate_roots(double t, N_Vector ys, N_Vector yps, double* g) {
    system_.roots(t, N_VGetArrayPointer(ys), N_VGetArrayPointer(yps), g);
  }

  // The root arrays for the system's root_count().
  void size_roots() {
    roots_ = system_.root_count();
    direction_.assign(roots_, 0);
    if (roots_ > 0) system_.root_directions(direction_.data());
    g_lo_.assign(roots_, 1.0);
    g_hi_ = g_mid_ = g_end_ = g_lo_;
    found_.assign(std::max(roots_, 1), 0);
    found_since_ = found_;
    end_known_ = false;
  }

  // A crossing from a to b that the root's direction reports (a start at 0 is none).
  bool crosses(int i, double a, double b) const {
    return (a < 0.0 && b >= 0.0 && direction_[i] >= 0) ||
           (a > 0.0 && b <= 0.0 && direction_[i] <= 0);
  }

  // Watched roots are refreshed at most `refresh` apart, before the next interval is
  // checked; an interval is at most a step long, so it ends within `horizon` of the
  // refresh that chose its roots.
  void refresh_roots_at(double t) {
    last_refresh_ = t;
    if (refresh_ <= 0.0) return;
    const DaeSystem::RootChange change =
        system_.refresh_roots(t, N_VGetArrayPointer(y_cur_.get()), horizon_);
    if (change == DaeSystem::RootChange::kNone) return;
    end_known_ = false;
    if (change == DaeSystem::RootChange::kResized) {
      size_roots();
    } else {
      system_.root_directions(direction_.data());
    }
    evaluate_roots(t, y_cur_.get(), yp_cur_.get(), g_lo_.data());
  }

  // --- The march --------------------------------------------------------------------------

  void accept(double t) {
    if (accepted_) accepted_(t, y(), yp());
  }

  // The state on IDA's interpolant at t (within its last step).
  void interpolate(double t, N_Vector ys, N_Vector yps, bool derivative = true) {
    check(IDAGetDky(mem_.get(), t, 0, ys), "IDAGetDky", t);
    if (derivative) check(IDAGetDky(mem_.get(), t, 1, yps), "IDAGetDky", t);
  }

  // One IDA step beyond t_cur_, counted against the sample's step limit.
  void take_step(double tk) {
    sunrealtype tret = t_cur_;
    // (The output time only sizes IDA's first step after an initialisation; at least a
    // longest step ahead, so that an event just before a sample does not make it tiny.)
    const double tout = std::max(tk, t_cur_ + (max_step_ > 0.0 ? max_step_ : dt_));
    const int flag = IDASolve(mem_.get(), tout, &tret, y_.get(), yp_.get(), IDA_ONE_STEP);
    rethrow_callback_error();
    check(flag, "IDASolve", tret);
    t_ida_ = tret;
    if (static_cast<double>(++steps_) > step_limit_) {
      throw IntegrationError("more than " + format_number(step_limit_) +
                                 " steps before the output time " + format_number(tk) +
                                 " s (at t = " + format_number(t_ida_) + " s)",
                             t_ida_, IDA_TOO_MUCH_WORK);
    }
  }

  // The interval (t_cur_, t_hi] to check: to the end of IDA's step, or to the sample tk
  // inside it; its end's state into y_hi_, yp_hi_. Returns t_hi.
  double interval_end(double tk) {
    const double t_hi = std::min(t_ida_, tk);
    if (t_hi < t_ida_) {
      interpolate(t_hi, y_hi_.get(), yp_hi_.get());
    } else {
      N_VScale(1.0, y_.get(), y_hi_.get());
      N_VScale(1.0, yp_.get(), yp_hi_.get());
    }
    return t_hi;
  }

  // The roots at t_hi into g_hi_ and those that crossed since t_cur_ into crossed_.
  void find_crossings(double t_hi) {
    crossed_.clear();
    if (roots_ == 0) return;
    if (end_known_ && t_hi == t_end_) {
      std::copy(g_end_.begin(), g_end_.end(), g_hi_.begin());
      system_.roots_after_event(t_hi, N_VGetArrayPointer(y_hi_.get()),
                                N_VGetArrayPointer(yp_hi_.get()), found_since_.data(),
                                g_hi_.data());
    } else {
      evaluate_roots(t_hi, y_hi_.get(), yp_hi_.get(), g_hi_.data());
    }
    end_known_ = false;
    for (int i = 0; i < roots_; ++i) {
      if (crosses(i, g_lo_[i], g_hi_[i])) crossed_.push_back(i);
    }
  }

  // No event in (t_cur_, t_hi]: the march stands at t_hi.
  void advance_to(double t_hi) {
    t_cur_ = t_hi;
    std::swap(y_cur_, y_hi_);
    std::swap(yp_cur_, yp_hi_);
    std::swap(g_lo_, g_hi_);
    accept(t_cur_);
  }

  // The first crossing in (t_cur_, t_hi], and any root that crossed before it unseen (out
  // and back within the interval: checked on all the roots at the event). Keeps the roots
  // at the interval's end (g_end_) for after the event. Returns the event's time; its
  // state is y_hi_, yp_hi_, the roots there under the old modes g_mid_, and crossed_ lists
  // those that crossed.
  double locate_event(double t_hi) {
    std::copy(g_hi_.begin(), g_hi_.end(), g_end_.begin());
    std::fill(found_since_.begin(), found_since_.end(), 0);
    end_known_ = true;
    t_end_ = t_hi;
    while (true) {
      locate(t_cur_, t_hi);
      evaluate_roots(t_hi, y_hi_.get(), yp_hi_.get(), g_mid_.data());
      bool more = false;
      for (int i = 0; i < roots_; ++i) {
        if (crosses(i, g_lo_[i], g_mid_[i]) &&
            std::find(crossed_.begin(), crossed_.end(), i) == crossed_.end()) {
          crossed_.push_back(i);
          more = true;
        }
      }
      if (!more) break;
      std::sort(crossed_.begin(), crossed_.end());
      std::copy(g_mid_.begin(), g_mid_.end(), g_hi_.begin());
    }
    return t_hi;
  }

  // Locates the first crossing in (t_lo, t_hi] of the roots in crossed_ (each crossing
  // between g_lo_ and g_hi_), narrowing the bracket [t_lo, t_hi] until shorter than the
  // tolerance. On return t_hi, g_hi_ and y_hi_, yp_hi_ are the event and its state, and
  // crossed_ lists the roots crossing in the final bracket.
  void locate(double t_lo, double& t_hi) {
    const double tolerance =
        std::max(kEventTimeTolerance * (t_hi - t_lo),
                 100.0 * std::numeric_limits<double>::epsilon() * (std::abs(t_hi) + (t_hi - t_lo)));
    double weight = 1.0;  // Illinois: the weight of a bracket end kept twice in a row
    bool moved = false;   // t_hi is an iterate (its y' not interpolated unless needed)
    int side = 0;
    while (t_hi - t_lo > tolerance) {
      // The secant estimate of the earliest crossing.
      double fraction = 0.0;
      for (const int i : crossed_) {
        if (!crosses(i, g_lo_[i], g_hi_[i])) continue;
        fraction = std::max(fraction, g_hi_[i] / (g_hi_[i] - weight * g_lo_[i]));
      }
      double t_mid = t_hi - (t_hi - t_lo) * fraction;
      t_mid = std::min(std::max(t_mid, t_lo + 0.5 * tolerance), t_hi - 0.5 * tolerance);
      interpolate(t_mid, y_mid_.get(), yp_mid_.get(), roots_need_yp_);
      system_.roots_of(t_mid, N_VGetArrayPointer(y_mid_.get()), N_VGetArrayPointer(yp_mid_.get()),
                       crossed_, g_mid_.data());
      bool before = false;
      for (const int i : crossed_) before |= crosses(i, g_lo_[i], g_mid_[i]);
      const int now = before ? 1 : 2;
      weight = now != side ? 1.0 : (now == 1 ? 0.5 * weight : 2.0 * weight);
      side = now;
      if (before) {
        t_hi = t_mid;
        for (const int i : crossed_) g_hi_[i] = g_mid_[i];
        std::swap(y_hi_, y_mid_);
        std::swap(yp_hi_, yp_mid_);
        moved = true;
      } else {
        t_lo = t_mid;
        for (const int i : crossed_) g_lo_[i] = g_mid_[i];
      }
    }
    if (moved && !roots_need_yp_)
      check(IDAGetDky(mem_.get(), t_hi, 1, yp_hi_.get()), "IDAGetDky", t_hi);
    crossed_.erase(std::remove_if(crossed_.begin(), crossed_.end(),
                                  [&](int i) { return !crosses(i, g_lo_[i], g_hi_[i]); }),
                   crossed_.end());
  }

  // The event at t_event (located by locate_event): the march moves there, the system
  // handles it, and IDA restarts there if the system asks (toward the sample tk), else
  // the roots under the new modes follow from those under the old.
  void handle_event(double t_event, double tk) {
    same_time_events_ = t_event <= t_last_event_ ? same_time_events_ + 1 : 0;
    t_last_event_ = t_event;
    if (same_time_events_ > 1000) {
      throw IntegrationError(
          "more than 1000 events at t = " + format_number(t_event) + " s without time advancing",
          t_event, 0);
    }
    std::fill(found_.begin(), found_.end(), 0);
    for (const int i : crossed_) found_[i] = g_hi_[i] > g_lo_[i] ? 1 : -1;
    ++stats_.events;
    t_cur_ = t_event;
    std::swap(y_cur_, y_hi_);
    std::swap(yp_cur_, yp_hi_);
    if (system_.handle_event(t_cur_, found_.data(), N_VGetArrayPointer(y_cur_.get()),
                             N_VGetArrayPointer(yp_cur_.get()))) {
      restart(t_cur_);
      consistent_initial_conditions(t_cur_, tk);
      t_ida_ = t_cur_;
      end_known_ = false;
      // The roots under the new modes (of a state the initial conditions may move).
      evaluate_roots(t_cur_, y_cur_.get(), yp_cur_.get(), g_lo_.data());
      accept(t_cur_);
    } else {
      // The roots under the new modes, from those under the old (g_mid_, at the event).
      for (int i = 0; i < roots_; ++i) {
        if (found_[i] != 0) found_since_[i] = found_[i];
      }
      std::copy(g_mid_.begin(), g_mid_.end(), g_lo_.begin());
      system_.roots_after_event(t_cur_, N_VGetArrayPointer(y_cur_.get()),
                                N_VGetArrayPointer(yp_cur_.get()), found_.data(), g_lo_.data());
    }
  }

  // Sets the thread's message log for the run, and back on the way out.
  struct LogScope {
    explicit LogScope(MessageLog* l) : previous(t_log) { t_log = l; }
    ~LogScope() { t_log = previous; }
    LogScope(const LogScope&) = delete;
    LogScope& operator=(const LogScope&) = delete;
    MessageLog* previous;
  };

  DaeSystem& system_;
  const int n_;
  const double t0_, dt_;
  const IntegratorOptions& options_;
  const MarchObserver& accepted_;

  // The SUNDIALS objects, in the order they are created (and freed in reverse).
  ContextPtr ctx_;
  MessageLog log_;
  std::optional<LogScope> log_scope_;
  VectorPtr y_, yp_, id_;  // IDA's state, derivative and differential components
  bool has_algebraic_ = false;
  CallbackData data_;
  IdaPtr mem_;
  VectorPtr atol_;
  NewtonPtr newton_;
  MatrixPtr matrix_;
  SolverPtr solver_;
  VectorPtr y_cur_, yp_cur_, y_hi_, yp_hi_, y_mid_, yp_mid_;  // create_march_vectors

  // Step limits (set_step_limits): the roots' refresh interval, the longest step, and the
  // horizon over which a refresh watches roots, s.
  double refresh_ = 0.0, max_step_ = 0.0, horizon_ = 0.0;

  IntegratorStats stats_;
  Counters since_;  // counters at the start of the current IDA life

  // Where the march stands: events located and handled up to t_cur_ (the state y_cur_,
  // yp_cur_), and the end of IDA's last step.
  double t_cur_, t_ida_;
  // The budget of the output interval being marched (march_to): the steps allowed and
  // taken, and the events at one time in a row.
  double step_limit_ = 0.0;
  long steps_ = 0;
  int same_time_events_ = 0;
  double t_last_event_ = 0.0;

  // The roots: their number and directions, at the interval's ends and inside it, those
  // that crossed, and the crossings found at an event.
  int roots_ = 0;
  std::vector<int> direction_, found_ = std::vector<int>(1, 0), crossed_;
  std::vector<double> g_lo_, g_hi_, g_mid_;
  // The roots at the end t_end_ of the interval last checked, kept for the rest of that
  // interval after an event that needs no restart: only the roots of the elements whose
  // modes the events since changed (found_since_) are evaluated there again.
  std::vector<double> g_end_;
  std::vector<int> found_since_;
  bool end_known_ = false;
  double t_end_;
  // Whether locating needs y' at the iterates (the event's own state gets it either way).
  bool roots_need_yp_ = true;
  double last_refresh_;  // the time of the last refresh_roots_at
};

}  // namespace

IntegratorStats integrate(DaeSystem& system, double t0, std::vector<double>& y0,
                          std::vector<double>& yp0, double t_first, double dt, long samples,
                          const IntegratorOptions& options, const SampleObserver& observer,
                          const std::function<bool(double)>& interrupted,
                          const MarchObserver& accepted) {
  const auto wall_start = std::chrono::steady_clock::now();
  const int n = system.size();
  BELTCORE_DEMAND(n > 0 && static_cast<int>(y0.size()) == n && static_cast<int>(yp0.size()) == n,
                  "integrate: state sizes");
  BELTCORE_DEMAND(dt > 0.0 && t_first >= t0 && samples >= 0, "integrate: sample grid");
  BELTCORE_DEMAND(options.absolute_tolerances.empty() ||
                      static_cast<int>(options.absolute_tolerances.size()) == n,
                  "integrate: absolute_tolerances size");
  Integration integration(system, t0, dt, options, interrupted, accepted);
  integration.set_up(y0, yp0);
  integration.start(t_first);
  // March over the exact output grid.
  for (long k = 0; k < samples; ++k) {
    const double tk = t_first + static_cast<double>(k) * dt;
    integration.march_to(tk);
    observer(k, tk, integration.y(), integration.yp());
    if (interrupted && interrupted(tk)) {
      throw IntegrationError("interrupted at t = " + format_number(tk) + " s", tk, 0);
    }
  }
  IntegratorStats stats = integration.finish(y0, yp0);
  stats.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return stats;
}

}  // namespace beltcore
