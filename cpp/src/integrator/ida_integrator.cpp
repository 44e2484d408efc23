#include "beltcore/integrator/ida_integrator.hpp"

#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>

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
struct IdaDeleter {
  void operator()(void* mem) const { IDAFree(&mem); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using SolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter>;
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
  // slot of each entry in them.
  bool fixed = false;
  std::vector<sunindextype> fixed_pointers, fixed_indices, slots;
  std::vector<double> values;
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

int root_callback(sunrealtype t, N_Vector y, N_Vector yp, sunrealtype* g, void* user) {
  auto* data = static_cast<CallbackData*>(user);
  try {
    data->system->roots(t, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), g);
    return 0;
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
      // Values in the system's fixed entry order, scattered into their slots.
      data->system->jacobian_values(t, cj, N_VGetArrayPointer(y), N_VGetArrayPointer(yp),
                                    data->values.data());
      const auto nnz = static_cast<sunindextype>(data->fixed_indices.size());
      std::copy(data->fixed_pointers.begin(), data->fixed_pointers.end(), pointers);
      std::copy(data->fixed_indices.begin(), data->fixed_indices.end(), indices);
      std::fill(values, values + nnz, 0.0);
      for (std::size_t k = 0; k < data->slots.size(); ++k)
        values[data->slots[k]] += data->values[k];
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
                          const std::function<bool(double)>& interrupted) {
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
  const sunindextype capacity =
      data.fixed ? std::max<sunindextype>(static_cast<sunindextype>(data.fixed_indices.size()), 1)
                 : std::max(system.jacobian_capacity(), n);
  MatrixPtr matrix(
      check_created(SUNSparseMatrix(n, n, capacity, CSC_MAT, ctx.get()), "sparse Jacobian"));
  install_sparse_matrix_kernels(matrix.get());
  SolverPtr solver(check_created(make_klu_solver(ctx.get()), "KLU solver"));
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
  check(IDASetMaxNumSteps(mem.get(), options.max_steps_per_sample), "IDASetMaxNumSteps", t0);
  check(IDASetMaxOrd(mem.get(), options.max_order), "IDASetMaxOrd", t0);
  if (refresh > 0.0) system.refresh_roots(t0, N_VGetArrayPointer(y.get()), horizon);
  int roots = 0;
  std::vector<int> found(1, 0), direction;
  // (Re)initialises IDA's root finding for the system's present root functions.
  auto init_roots = [&](double t) {
    roots = system.root_count();
    found.assign(std::max(roots, 1), 0);
    if (roots == 0) return;
    check(IDARootInit(mem.get(), roots, root_callback), "IDARootInit", t);
    direction.assign(roots, 0);
    system.root_directions(direction.data());
    check(IDASetRootDirection(mem.get(), direction.data()), "IDASetRootDirection", t);
  };
  init_roots(t0);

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
  // Consistent initial conditions, at t0 or after a re-initialisation at t.
  auto consistent_ic = [&](double t, double toward) {
    if (!options.compute_initial_conditions || !has_algebraic) return;
    const double tout1 = toward > t ? toward : t + (dt > 0 ? dt : 1e-6);
    const int flag = IDACalcIC(mem.get(), IDA_YA_YDP_INIT, tout1);
    rethrow_callback_error();
    check(flag, "IDACalcIC", t);
    check(IDAGetConsistentIC(mem.get(), y.get(), yp.get()), "IDAGetConsistentIC", t);
  };
  consistent_ic(t0, t_first > t0 ? t_first : t0 + dt);

  auto restart = [&](double t) {
    const Counters now = read_counters(mem.get());
    accumulate(stats, now, since);
    check(IDAReInit(mem.get(), t, y.get(), yp.get()), "IDAReInit", t);
    since = read_counters(mem.get());
    // The linear solver's counters restart at its initialisation in the next
    // IDASolve, not here (IDA's own restart at IDAReInit).
    since.jacobians = since.linear_residuals = 0;
    ++stats.reinitialisations;
  };
  auto refresh_roots_at = [&](double t) {
    switch (system.refresh_roots(t, N_VGetArrayPointer(y.get()), horizon)) {
      case DaeSystem::RootChange::kNone:
        break;
      case DaeSystem::RootChange::kReassigned:
        system.root_directions(direction.data());
        check(IDASetRootDirection(mem.get(), direction.data()), "IDASetRootDirection", t);
        break;
      case DaeSystem::RootChange::kResized:
        restart(t);
        init_roots(t);
        break;
    }
  };

  // March over the exact output grid, handling events on the way.
  double t_now = t0;
  for (long k = 0; k < samples; ++k) {
    const double tk = t_first + static_cast<double>(k) * dt;
    if (tk > t_now) {
      int same_time_roots = 0;
      double t_last_root = t_now;
      while (true) {
        // Watch the roots that may cross before the next refresh (y is the state at
        // t_now). A resized pool restarts IDA; reassigned slots keep their signs.
        if (refresh > 0.0) refresh_roots_at(t_now);
        sunrealtype tret = t_now;
        // The next sample itself when it is due within the refresh interval (give or take
        // rounding: t_now + refresh may fall an ulp short of the sample time, which would
        // make IDA check the roots over other subintervals than with every root watched).
        const bool sample_due = refresh <= 0.0 || tk - t_now <= refresh * (1.0 + 1e-9);
        const double tout = sample_due ? tk : t_now + refresh;
        const int flag = IDASolve(mem.get(), tout, &tret, y.get(), yp.get(), IDA_NORMAL);
        rethrow_callback_error();
        if (flag >= 0 && flag != IDA_ROOT_RETURN && tout < tk) {
          t_now = tret;
          continue;
        }
        if (flag == IDA_ROOT_RETURN) {
          t_now = tret;
          same_time_roots = tret <= t_last_root ? same_time_roots + 1 : 0;
          t_last_root = tret;
          if (same_time_roots > 1000) {
            throw IntegrationError(
                "more than 1000 events at t = " + format_number(tret) + " s without time advancing",
                tret, flag);
          }
          check(IDAGetRootInfo(mem.get(), found.data()), "IDAGetRootInfo", tret);
          ++stats.events;
          if (system.handle_event(tret, found.data(), N_VGetArrayPointer(y.get()),
                                  N_VGetArrayPointer(yp.get()))) {
            restart(tret);
            consistent_ic(tret, tk);
            // An event on the sample time itself: the re-initialised state is the sample
            // (IDA cannot start a step of zero length).
            if (tk - tret <= 1e-12 * std::max(1.0, std::abs(tk))) break;
          }
          continue;
        }
        check(flag, "IDASolve", tret);
        break;
      }
      t_now = tk;
    }
    observer(k, tk, N_VGetArrayPointer(y.get()), N_VGetArrayPointer(yp.get()));
    if (interrupted && interrupted(tk)) {
      throw IntegrationError("interrupted at t = " + format_number(tk) + " s", tk, 0);
    }
  }

  // Totals and the final state.
  accumulate(stats, read_counters(mem.get()), since);
  sunrealtype last = 0.0;
  if (IDAGetLastStep(mem.get(), &last) == IDA_SUCCESS) stats.last_step_s = last;
  std::copy(N_VGetArrayPointer(y.get()), N_VGetArrayPointer(y.get()) + n, y0.begin());
  std::copy(N_VGetArrayPointer(yp.get()), N_VGetArrayPointer(yp.get()) + n, yp0.begin());
  stats.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return stats;
}

}  // namespace beltcore
