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

  // Context, vectors, matrix, solver, IDA memory.
  SUNContext raw_ctx = nullptr;
#if SUNDIALS_VERSION_MAJOR >= 7
  check(SUNContext_Create(SUN_COMM_NULL, &raw_ctx), "SUNContext_Create", t0);
#else
  check(SUNContext_Create(nullptr, &raw_ctx), "SUNContext_Create", t0);
#endif
  ContextPtr ctx(raw_ctx);
  MessageLog log;
  struct LogScope {
    explicit LogScope(MessageLog* l) : previous(t_log) { t_log = l; }
    ~LogScope() { t_log = previous; }
    MessageLog* previous;
  } log_scope(&log);
#if SUNDIALS_VERSION_MAJOR >= 7
  check(SUNContext_ClearErrHandlers(ctx.get()), "SUNContext_ClearErrHandlers", t0);
  check(SUNContext_PushErrHandler(ctx.get(), error_handler, &log), "SUNContext_PushErrHandler", t0);
#endif
  // Compiled vector kernels with fused operations (one pass over memory for IDA's
  // linear combinations of its history in prediction and interpolation); IDA's own
  // vectors are cloned from y and inherit them.
  auto new_vector = [&](const char* what) {
    VectorPtr v(check_created(N_VNew_Serial(n, ctx.get()), what));
    check(install_serial_vector_kernels(v.get()), "N_VEnableFusedOps_Serial", t0);
    return v;
  };
  VectorPtr y = new_vector("state vector");
  VectorPtr yp = new_vector("derivative vector");
  VectorPtr id = new_vector("id vector");
  std::copy(y0.begin(), y0.end(), N_VGetArrayPointer(y.get()));
  std::copy(yp0.begin(), yp0.end(), N_VGetArrayPointer(yp.get()));
  system.differential_ids(N_VGetArrayPointer(id.get()));
  bool has_algebraic = false;
  for (int i = 0; i < n; ++i) has_algebraic |= N_VGetArrayPointer(id.get())[i] == 0.0;

  CallbackData data;
  data.system = &system;
  data.interrupted = &interrupted;
  IdaPtr mem(check_created(IDACreate(ctx.get()), "IDA memory"));
  check(IDAInit(mem.get(), residual_callback, t0, y.get(), yp.get()), "IDAInit", t0);
  check(IDASetUserData(mem.get(), &data), "IDASetUserData", t0);
#if SUNDIALS_VERSION_MAJOR < 7
  check(IDASetErrHandlerFn(mem.get(), error_handler, &log), "IDASetErrHandlerFn", t0);
#endif
  VectorPtr atol;
  if (options.absolute_tolerances.empty()) {
    check(IDASStolerances(mem.get(), options.relative_tolerance, options.absolute_tolerance),
          "IDASStolerances", t0);
  } else {
    atol = new_vector("tolerance vector");
    std::copy(options.absolute_tolerances.begin(), options.absolute_tolerances.end(),
              N_VGetArrayPointer(atol.get()));
    check(IDASVtolerances(mem.get(), options.relative_tolerance, atol.get()), "IDASVtolerances",
          t0);
  }
  {
    std::vector<int> rows, columns;
    if (system.jacobian_structure(rows, columns)) compress_structure(n, rows, columns, data);
  }
  if (data.fixed) {
    std::vector<double> coefficients(data.values.size(), 0.0);
    data.cj_split = system.jacobian_cj_coefficients(coefficients.data());
    // dF/dy' on the first entries of their slots, apart; a coefficient on a slot's later
    // entry (not the case for the systems here) evaluates every setup at its cj instead.
    for (std::size_t k = 0; k < coefficients.size(); ++k) {
      if (coefficients[k] != 0.0 && !data.first_of_slot[k]) data.cj_split = false;
    }
    if (data.cj_split) {
      std::vector<std::pair<int, int>> ordered;
      for (const auto& [k, slot] : data.ordered) {
        if (coefficients[k] != 0.0) {
          data.cj_entries.push_back({k, slot, coefficients[k]});
        } else {
          ordered.emplace_back(k, slot);
        }
      }
      data.ordered = std::move(ordered);
      data.dfdy.assign(data.values.size(), 0.0);
      data.values = {};  // (dfdy holds the entries)
    }
    data.ordered_at.assign(data.slots.size() + 1, 0);
    std::size_t place = 0;
    for (std::size_t k = 0; k < data.ordered_at.size(); ++k) {
      while (place < data.ordered.size() && data.ordered[place].first < static_cast<int>(k)) {
        ++place;
      }
      data.ordered_at[k] = static_cast<int>(place);
    }
    data.reuse_dfdy = options.reuse_jacobian;
  }
  // IDA's Newton solver (as IDA makes its own), kept to read its convergence failures.
  NewtonPtr newton(check_created(SUNNonlinSol_Newton(y.get(), ctx.get()), "Newton solver"));
  check(IDASetNonlinearSolver(mem.get(), newton.get()), "IDASetNonlinearSolver", t0);
  data.newton = newton.get();
  data.ida = mem.get();
  const sunindextype capacity =
      data.fixed ? std::max<sunindextype>(static_cast<sunindextype>(data.fixed_indices.size()), 1)
                 : std::max(system.jacobian_capacity(), n);
  MatrixPtr matrix(
      check_created(SUNSparseMatrix(n, n, capacity, CSC_MAT, ctx.get()), "sparse Jacobian"));
  install_sparse_matrix_kernels(matrix.get(), data.fixed);
  SolverPtr solver(
      check_created(make_klu_solver(ctx.get(), options.chain_factorisation), "KLU solver"));
  check(IDASetLinearSolver(mem.get(), solver.get(), matrix.get()), "IDASetLinearSolver", t0);
  check(IDASetJacFn(mem.get(), jacobian_callback), "IDASetJacFn", t0);
  check(IDASetId(mem.get(), id.get()), "IDASetId", t0);
  // Watched roots are refreshed at most `refresh` apart; a step is at most that long, so
  // a step checked for roots ends within `horizon` of the refresh that chose them.
  const double refresh = system.root_refresh_interval_s();
  double max_step = options.max_step_s;
  if (refresh > 0.0) max_step = max_step > 0.0 ? std::min(max_step, refresh) : refresh;
  const double horizon = refresh + 2.0 * max_step;
  if (max_step > 0.0) check(IDASetMaxStep(mem.get(), max_step), "IDASetMaxStep", t0);
  if (options.initial_step_s > 0.0) {
    check(IDASetInitStep(mem.get(), options.initial_step_s), "IDASetInitStep", t0);
  }
  check(IDASetMaxOrd(mem.get(), options.max_order), "IDASetMaxOrd", t0);
  check(IDASetDeltaCjLSetup(mem.get(), options.jacobian_cj_change), "IDASetDeltaCjLSetup", t0);
  check(IDASetEtaFixedStepBounds(mem.get(), 1.0, options.min_step_growth),
        "IDASetEtaFixedStepBounds", t0);

  // The state where the march stands (events located and handled up to t_cur), the end
  // of the interval being checked for roots, and a point inside it while locating.
  VectorPtr y_cur = new_vector("state at the march");
  VectorPtr yp_cur = new_vector("derivative at the march");
  VectorPtr y_hi = new_vector("state at the interval end");
  VectorPtr yp_hi = new_vector("derivative at the interval end");
  VectorPtr y_mid = new_vector("state inside the interval");
  VectorPtr yp_mid = new_vector("derivative inside the interval");
  N_VScale(1.0, y.get(), y_cur.get());
  N_VScale(1.0, yp.get(), yp_cur.get());

  IntegratorStats stats;
  Counters since;  // counters at the start of the current IDA life
  auto rethrow_callback_error = [&] {
    if (data.stop) {
      throw IntegrationError("interrupted at t = " + format_number(data.stop_time) + " s",
                             data.stop_time, 0);
    }
    if (data.error) {
      std::exception_ptr error = data.error;
      data.error = nullptr;
      std::rethrow_exception(error);
    }
  };
  // Roots: evaluated by the system's callbacks outside IDA (any exception propagates).
  auto evaluate_roots = [&](double t, N_Vector ys, N_Vector yps, double* g) {
    system.roots(t, N_VGetArrayPointer(ys), N_VGetArrayPointer(yps), g);
  };
  // Consistent initial conditions, at t0 or after a re-initialisation at t (y_cur, yp_cur).
  auto consistent_ic = [&](double t, double toward) {
    if (!options.compute_initial_conditions || !has_algebraic) return;
    const double tout1 = toward > t ? toward : t + (dt > 0 ? dt : 1e-6);
    const int flag = IDACalcIC(mem.get(), IDA_YA_YDP_INIT, tout1);
    rethrow_callback_error();
    check(flag, "IDACalcIC", t);
    check(IDAGetConsistentIC(mem.get(), y_cur.get(), yp_cur.get()), "IDAGetConsistentIC", t);
  };
  consistent_ic(t0, t_first > t0 ? t_first : t0 + dt);

  auto restart = [&](double t) {
    const Counters now = read_counters(mem.get());
    accumulate(stats, now, since);
    check(IDAReInit(mem.get(), t, y_cur.get(), yp_cur.get()), "IDAReInit", t);
    ++data.life;
    since = read_counters(mem.get());
    // The linear solver's counters restart at its initialisation in the next
    // IDASolve, not here (IDA's own restart at IDAReInit).
    since.jacobians = since.linear_residuals = 0;
    ++stats.reinitialisations;
  };

  // Events are located here, not by IDA's root finding: IDA takes one step at a time and
  // every step's interval is checked for sign changes of the roots at its end; a crossing
  // is located on IDA's interpolant by the Illinois method over the roots that crossed
  // alone (IDA's own search evaluates every root at every iterate, over a pool of a
  // thousand slots, and iterates down to 100 ulp of t), to a bracket of
  // kEventTimeTolerance. The roots that crossed within the final bracket are reported
  // together, at its end (on the crossed side of every one of them).
  constexpr double kEventTimeTolerance = 1e-9;  // of the interval searched, and 100 ulp of t
  int roots = 0;
  std::vector<int> direction, found(1, 0), crossed;
  std::vector<double> g_lo, g_hi, g_mid;
  // The roots at the end t_end of the interval last checked, kept for the rest of that
  // interval after an event that needs no restart: only the roots of the elements whose
  // modes the events since changed (found_since) are evaluated there again.
  std::vector<double> g_end;
  std::vector<int> found_since;
  bool end_known = false;
  double t_end = t0;
  auto size_roots = [&] {
    roots = system.root_count();
    direction.assign(roots, 0);
    if (roots > 0) system.root_directions(direction.data());
    g_lo.assign(roots, 1.0);
    g_hi = g_mid = g_end = g_lo;
    found.assign(std::max(roots, 1), 0);
    found_since = found;
    end_known = false;
  };
  // A crossing from a to b that the root's direction reports (a start at 0 is none).
  auto crosses = [&](int i, double a, double b) {
    return (a < 0.0 && b >= 0.0 && direction[i] >= 0) || (a > 0.0 && b <= 0.0 && direction[i] <= 0);
  };
  // Watched roots are refreshed at most `refresh` apart, before the next interval is
  // checked; an interval is at most a step long, so it ends within `horizon` of the
  // refresh that chose its roots.
  double last_refresh = t0;
  auto refresh_roots_at = [&](double t) {
    last_refresh = t;
    if (refresh <= 0.0) return;
    const DaeSystem::RootChange change =
        system.refresh_roots(t, N_VGetArrayPointer(y_cur.get()), horizon);
    if (change == DaeSystem::RootChange::kNone) return;
    end_known = false;
    if (change == DaeSystem::RootChange::kResized) {
      size_roots();
    } else {
      system.root_directions(direction.data());
    }
    evaluate_roots(t, y_cur.get(), yp_cur.get(), g_lo.data());
  };
  size_roots();
  refresh_roots_at(t0);
  if (roots > 0) evaluate_roots(t0, y_cur.get(), yp_cur.get(), g_lo.data());
  auto accept = [&](double t) {
    if (accepted) accepted(t, N_VGetArrayPointer(y_cur.get()), N_VGetArrayPointer(yp_cur.get()));
  };
  accept(t0);

  // The state on IDA's interpolant at t (within its last step).
  auto interpolate = [&](double t, N_Vector ys, N_Vector yps, bool derivative = true) {
    check(IDAGetDky(mem.get(), t, 0, ys), "IDAGetDky", t);
    if (derivative) check(IDAGetDky(mem.get(), t, 1, yps), "IDAGetDky", t);
  };
  // Whether the location's iterates need y' (the event's own state gets it either way).
  const bool roots_need_yp = system.roots_use_derivatives();
  // Locates the first crossing in (t_lo, t_hi] of the roots in `crossed` (each crossing
  // between g_lo and g_hi), narrowing the bracket [t_lo, t_hi] until shorter than the
  // tolerance. On return t_hi, g_hi and y_hi, yp_hi are the event and its state, and
  // `crossed` lists the roots crossing in the final bracket.
  auto locate = [&](double t_lo, double& t_hi) {
    const double tolerance =
        std::max(kEventTimeTolerance * (t_hi - t_lo),
                 100.0 * std::numeric_limits<double>::epsilon() * (std::abs(t_hi) + (t_hi - t_lo)));
    double weight = 1.0;  // Illinois: the weight of a bracket end kept twice in a row
    bool moved = false;   // t_hi is an iterate (its y' not interpolated unless needed)
    int side = 0;
    while (t_hi - t_lo > tolerance) {
      // The secant estimate of the earliest crossing.
      double fraction = 0.0;
      for (const int i : crossed) {
        if (!crosses(i, g_lo[i], g_hi[i])) continue;
        fraction = std::max(fraction, g_hi[i] / (g_hi[i] - weight * g_lo[i]));
      }
      double t_mid = t_hi - (t_hi - t_lo) * fraction;
      t_mid = std::min(std::max(t_mid, t_lo + 0.5 * tolerance), t_hi - 0.5 * tolerance);
      interpolate(t_mid, y_mid.get(), yp_mid.get(), roots_need_yp);
      system.roots_of(t_mid, N_VGetArrayPointer(y_mid.get()), N_VGetArrayPointer(yp_mid.get()),
                      crossed, g_mid.data());
      bool before = false;
      for (const int i : crossed) before |= crosses(i, g_lo[i], g_mid[i]);
      const int now = before ? 1 : 2;
      weight = now != side ? 1.0 : (now == 1 ? 0.5 * weight : 2.0 * weight);
      side = now;
      if (before) {
        t_hi = t_mid;
        for (const int i : crossed) g_hi[i] = g_mid[i];
        std::swap(y_hi, y_mid);
        std::swap(yp_hi, yp_mid);
        moved = true;
      } else {
        t_lo = t_mid;
        for (const int i : crossed) g_lo[i] = g_mid[i];
      }
    }
    if (moved && !roots_need_yp)
      check(IDAGetDky(mem.get(), t_hi, 1, yp_hi.get()), "IDAGetDky", t_hi);
    crossed.erase(std::remove_if(crossed.begin(), crossed.end(),
                                 [&](int i) { return !crosses(i, g_lo[i], g_hi[i]); }),
                  crossed.end());
  };

  // March over the exact output grid, handling events on the way.
  double t_cur = t0;  // events located and handled up to here; the state y_cur, yp_cur
  double t_ida = t0;  // the end of IDA's last step
  // The steps allowed per output interval follow its length (max_steps_per_sample).
  const double step_unit = max_step > 0.0 ? max_step : dt;
  for (long k = 0; k < samples; ++k) {
    const double tk = t_first + static_cast<double>(k) * dt;
    const double step_limit =
        static_cast<double>(options.max_steps_per_sample) +
        static_cast<double>(options.max_steps_per_max_step) * std::ceil((tk - t_cur) / step_unit);
    long steps = 0;
    int same_time_events = 0;
    double t_last_event = t_cur;
    while (t_cur < tk) {
      if (refresh > 0.0 && t_cur - last_refresh >= refresh) refresh_roots_at(t_cur);
      if (t_ida <= t_cur) {
        sunrealtype tret = t_cur;
        // (The output time only sizes IDA's first step after an initialisation; at least a
        // longest step ahead, so that an event just before a sample does not make it tiny.)
        const double tout = std::max(tk, t_cur + (max_step > 0.0 ? max_step : dt));
        const int flag = IDASolve(mem.get(), tout, &tret, y.get(), yp.get(), IDA_ONE_STEP);
        rethrow_callback_error();
        check(flag, "IDASolve", tret);
        t_ida = tret;
        if (static_cast<double>(++steps) > step_limit) {
          throw IntegrationError("more than " + format_number(step_limit) +
                                     " steps before the output time " + format_number(tk) +
                                     " s (at t = " + format_number(t_ida) + " s)",
                                 t_ida, IDA_TOO_MUCH_WORK);
        }
      }
      // The interval (t_cur, t_hi]: to the end of IDA's step, or to the sample inside it.
      double t_hi = std::min(t_ida, tk);
      if (t_hi < t_ida) {
        interpolate(t_hi, y_hi.get(), yp_hi.get());
      } else {
        N_VScale(1.0, y.get(), y_hi.get());
        N_VScale(1.0, yp.get(), yp_hi.get());
      }
      crossed.clear();
      if (roots > 0) {
        if (end_known && t_hi == t_end) {
          std::copy(g_end.begin(), g_end.end(), g_hi.begin());
          system.roots_after_event(t_hi, N_VGetArrayPointer(y_hi.get()),
                                   N_VGetArrayPointer(yp_hi.get()), found_since.data(),
                                   g_hi.data());
        } else {
          evaluate_roots(t_hi, y_hi.get(), yp_hi.get(), g_hi.data());
        }
        end_known = false;
        for (int i = 0; i < roots; ++i) {
          if (crosses(i, g_lo[i], g_hi[i])) crossed.push_back(i);
        }
      }
      if (crossed.empty()) {
        t_cur = t_hi;
        std::swap(y_cur, y_hi);
        std::swap(yp_cur, yp_hi);
        std::swap(g_lo, g_hi);
        accept(t_cur);
        continue;
      }
      // An event: the first crossing, and any root that crossed before it unseen (out and
      // back within the interval: checked on all the roots at the event).
      std::copy(g_hi.begin(), g_hi.end(), g_end.begin());
      std::fill(found_since.begin(), found_since.end(), 0);
      end_known = true;
      t_end = t_hi;
      while (true) {
        locate(t_cur, t_hi);
        evaluate_roots(t_hi, y_hi.get(), yp_hi.get(), g_mid.data());
        bool more = false;
        for (int i = 0; i < roots; ++i) {
          if (crosses(i, g_lo[i], g_mid[i]) &&
              std::find(crossed.begin(), crossed.end(), i) == crossed.end()) {
            crossed.push_back(i);
            more = true;
          }
        }
        if (!more) break;
        std::sort(crossed.begin(), crossed.end());
        std::copy(g_mid.begin(), g_mid.end(), g_hi.begin());
      }
      same_time_events = t_hi <= t_last_event ? same_time_events + 1 : 0;
      t_last_event = t_hi;
      if (same_time_events > 1000) {
        throw IntegrationError(
            "more than 1000 events at t = " + format_number(t_hi) + " s without time advancing",
            t_hi, 0);
      }
      std::fill(found.begin(), found.end(), 0);
      for (const int i : crossed) found[i] = g_hi[i] > g_lo[i] ? 1 : -1;
      ++stats.events;
      t_cur = t_hi;
      std::swap(y_cur, y_hi);
      std::swap(yp_cur, yp_hi);
      if (system.handle_event(t_cur, found.data(), N_VGetArrayPointer(y_cur.get()),
                              N_VGetArrayPointer(yp_cur.get()))) {
        restart(t_cur);
        consistent_ic(t_cur, tk);
        t_ida = t_cur;
        end_known = false;
        // The roots under the new modes (of a state the initial conditions may move).
        evaluate_roots(t_cur, y_cur.get(), yp_cur.get(), g_lo.data());
        accept(t_cur);
      } else {
        // The roots under the new modes, from those under the old (g_mid, at the event).
        for (int i = 0; i < roots; ++i) {
          if (found[i] != 0) found_since[i] = found[i];
        }
        std::copy(g_mid.begin(), g_mid.end(), g_lo.begin());
        system.roots_after_event(t_cur, N_VGetArrayPointer(y_cur.get()),
                                 N_VGetArrayPointer(yp_cur.get()), found.data(), g_lo.data());
      }
    }
    observer(k, tk, N_VGetArrayPointer(y_cur.get()), N_VGetArrayPointer(yp_cur.get()));
    if (interrupted && interrupted(tk)) {
      throw IntegrationError("interrupted at t = " + format_number(tk) + " s", tk, 0);
    }
  }

  // Totals and the final state.
  accumulate(stats, read_counters(mem.get()), since);
  stats.jacobian_reuses = data.dfdy_reuses;
  stats.chain_factorisations = klu_solver_chain_setups(solver.get());
  sunrealtype last = 0.0;
  if (IDAGetLastStep(mem.get(), &last) == IDA_SUCCESS) stats.last_step_s = last;
  std::copy(N_VGetArrayPointer(y_cur.get()), N_VGetArrayPointer(y_cur.get()) + n, y0.begin());
  std::copy(N_VGetArrayPointer(yp_cur.get()), N_VGetArrayPointer(yp_cur.get()) + n, yp0.begin());
  stats.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return stats;
}

}  // namespace beltcore
