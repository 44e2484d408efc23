#include "klu_solver.hpp"

#include <klu.h>
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>
#include <new>
#include <vector>

namespace beltcore {

namespace {

static_assert(sizeof(sunindextype) == sizeof(SuiteSparse_long),
              "the KLU solver uses KLU's long-index interface for SUNDIALS' index type");

// Below this reciprocal pivot-growth estimate a refactorisation (which reuses the old
// pivot order) is replaced by a factorisation with fresh partial pivoting.
constexpr double kRefactorRcond = 1e-10;

struct KluContent {
  klu_l_common common{};
  klu_l_symbolic* symbolic = nullptr;
  klu_l_numeric* numeric = nullptr;
  std::vector<sunindextype> pointers;  // pattern of the analysis
  std::vector<sunindextype> indices;
  sunindextype last_flag = 0;

  void clear_numeric() {
    if (numeric != nullptr) klu_l_free_numeric(&numeric, &common);
  }
  void clear() {
    clear_numeric();
    if (symbolic != nullptr) klu_l_free_symbolic(&symbolic, &common);
  }
};

KluContent* content(SUNLinearSolver s) { return static_cast<KluContent*>(s->content); }

SUNLinearSolver_Type get_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID get_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int initialize(SUNLinearSolver s) {
  content(s)->last_flag = 0;  // keeps the analysis: see the header
  return 0;
}

bool same_pattern(const KluContent& c, sunindextype n, const sunindextype* p,
                  const sunindextype* i) {
  return c.symbolic != nullptr && c.pointers.size() == static_cast<std::size_t>(n + 1) &&
         std::equal(p, p + n + 1, c.pointers.begin()) &&
         c.indices.size() == static_cast<std::size_t>(p[n]) &&
         std::equal(i, i + p[n], c.indices.begin());
}

int setup(SUNLinearSolver s, SUNMatrix a) {
  KluContent& c = *content(s);
  if (SUNSparseMatrix_SparseType(a) != CSC_MAT) return c.last_flag = SUNLS_ILL_INPUT;
  const sunindextype n = SUNSparseMatrix_Columns(a);
  sunindextype* p = SUNSparseMatrix_IndexPointers(a);
  sunindextype* i = SUNSparseMatrix_IndexValues(a);
  double* x = SUNSparseMatrix_Data(a);
  if (!same_pattern(c, n, p, i)) {
    c.clear();
    c.symbolic = klu_l_analyze(n, p, i, &c.common);
    if (c.symbolic == nullptr) return c.last_flag = SUNLS_PACKAGE_FAIL_UNREC;
    c.pointers.assign(p, p + n + 1);
    c.indices.assign(i, i + p[n]);
  }
  if (c.numeric != nullptr && klu_l_refactor(p, i, x, c.symbolic, c.numeric, &c.common) &&
      klu_l_rcond(c.symbolic, c.numeric, &c.common) && c.common.rcond >= kRefactorRcond) {
    return c.last_flag = 0;
  }
  c.clear_numeric();
  c.numeric = klu_l_factor(p, i, x, c.symbolic, &c.common);
  if (c.numeric == nullptr) {
    // A singular iteration matrix: IDA may recover with a smaller step.
    return c.last_flag =
               c.common.status == KLU_SINGULAR ? SUNLS_PACKAGE_FAIL_REC : SUNLS_PACKAGE_FAIL_UNREC;
  }
  return c.last_flag = 0;
}

int solve(SUNLinearSolver s, SUNMatrix a, N_Vector x, N_Vector b, sunrealtype /*tol*/) {
  KluContent& c = *content(s);
  if (c.numeric == nullptr) return c.last_flag = SUNLS_PACKAGE_FAIL_UNREC;
  const sunindextype n = SUNSparseMatrix_Columns(a);
  double* xd = N_VGetArrayPointer(x);
  const double* bd = N_VGetArrayPointer(b);
  if (xd != bd) std::copy(bd, bd + n, xd);
  if (!klu_l_solve(c.symbolic, c.numeric, n, 1, xd, &c.common)) {
    return c.last_flag = SUNLS_PACKAGE_FAIL_REC;
  }
  return c.last_flag = 0;
}

sunindextype last_flag(SUNLinearSolver s) { return content(s)->last_flag; }

int free_solver(SUNLinearSolver s) {
  if (s == nullptr) return 0;
  if (s->content != nullptr) {
    content(s)->clear();
    delete content(s);
    s->content = nullptr;
  }
  SUNLinSolFreeEmpty(s);
  return 0;
}

}  // namespace

SUNLinearSolver make_klu_solver(SUNContext ctx) {
  SUNLinearSolver s = SUNLinSolNewEmpty(ctx);
  if (s == nullptr) return nullptr;
  auto* c = new (std::nothrow) KluContent;
  if (c == nullptr || !klu_l_defaults(&c->common)) {
    delete c;
    SUNLinSolFreeEmpty(s);
    return nullptr;
  }
  s->content = c;
  s->ops->gettype = get_type;
  s->ops->getid = get_id;
  s->ops->initialize = initialize;
  s->ops->setup = setup;
  s->ops->solve = solve;
  s->ops->lastflag = last_flag;
  s->ops->free = free_solver;
  return s;
}

}  // namespace beltcore
