#include "klu_solver.hpp"

#include "beltcore/integrator/chain_factor.hpp"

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

// The reduction of a second-order iteration matrix J = [[D, E], [A, B]] (D, E diagonal,
// n = 2h) to its Schur complement S = B - A D^-1 E, of half the size: J x = b is
// D x1 + E x2 = b1, A x1 + B x2 = b2, so S x2 = b2 - A D^-1 b1 and x1 = D^-1 (b1 - E x2).
struct SecondOrder {
  sunindextype h = 0;
  std::vector<sunindextype> diagonal, coupling;  // (h) entry of D_ii and of E_ii in J
  std::vector<sunindextype> slot;                // (nnz J) entry of S it adds to, -1: D, E
  std::vector<sunindextype> pointers, indices;   // S, compressed columns
  std::vector<double> values, d, e, work;        // S's values, D, E, a right-hand side
  // A D^-1 without its zeros (most of the pattern: contacts out of touch), by rows (each
  // row's entries by ascending column), and a count per row to build it; or, where S
  // has the chain form, laid out by S's chain blocks (A's pattern is part of S's).
  std::vector<sunindextype> ad_pointers, ad_columns, ad_fill;
  std::vector<double> ad_values;
  ChainFactor* chain = nullptr;
  std::vector<double> ad_layout;
  std::vector<int> ad_coupled;  // its coupled chain blocks
};

struct KluContent {
  klu_l_common common{};
  klu_l_symbolic* symbolic = nullptr;
  klu_l_numeric* numeric = nullptr;
  bool analysed = false;               // the pattern below is analysed
  std::vector<sunindextype> pointers;  // pattern of the analysis (of J)
  std::vector<sunindextype> indices;
  bool reduced = false;  // factorising S (J has the second-order form) rather than J
  SecondOrder schur;
  // The chain factorisation, tried first where the matrix factorised has its form (KLU
  // analyses the pattern only when it is needed: a pattern of another form, or a chain
  // factorisation refused).
  bool chain_allowed = true, chain_form = false, chained = false;  // chained: the last setup
  ChainFactor chain;
  long chain_setups = 0;
  sunindextype last_flag = 0;

  void clear_numeric() {
    if (numeric != nullptr) klu_l_free_numeric(&numeric, &common);
  }
  void clear() {
    clear_numeric();
    if (symbolic != nullptr) klu_l_free_symbolic(&symbolic, &common);
    analysed = false;
  }
};

// Whether the pattern p, i (n columns) has the second-order form, and if so S's pattern
// and the slots of J's entries in it.
bool second_order_form(sunindextype n, const sunindextype* p, const sunindextype* i,
                       SecondOrder& r) {
  if (n < 2 || n % 2 != 0) return false;
  const sunindextype h = n / 2;
  r.h = h;
  r.diagonal.assign(h, -1);
  r.coupling.assign(h, -1);
  r.slot.assign(p[n], -1);
  // Each of the first h rows holds D_jj in column j and E_jj in column h + j, nothing else
  // (rows sorted within a column: the top block comes first).
  for (sunindextype c = 0; c < n; ++c) {
    const sunindextype j = c < h ? c : c - h;
    sunindextype k = p[c];
    if (k == p[c + 1] || i[k] != j) return false;
    if (k + 1 < p[c + 1] && i[k + 1] < h) return false;
    (c < h ? r.diagonal : r.coupling)[j] = k;
  }
  // S's column j: the rows of J's columns j and h + j below the top block, merged.
  r.pointers.assign(h + 1, 0);
  r.indices.clear();
  for (sunindextype j = 0; j < h; ++j) {
    sunindextype a = p[j] + 1, b = p[h + j] + 1;
    const sunindextype a_end = p[j + 1], b_end = p[h + j + 1];
    while (a < a_end || b < b_end) {
      const sunindextype row = std::min(a < a_end ? i[a] : n, b < b_end ? i[b] : n);
      const auto here = static_cast<sunindextype>(r.indices.size());
      r.indices.push_back(row - h);
      if (a < a_end && i[a] == row) r.slot[a++] = here;
      if (b < b_end && i[b] == row) r.slot[b++] = here;
    }
    r.pointers[j + 1] = static_cast<sunindextype>(r.indices.size());
  }
  r.values.assign(r.indices.size(), 0.0);
  r.d.assign(h, 0.0);
  r.e.assign(h, 0.0);
  r.work.assign(h, 0.0);
  return true;
}

// S's values from J's (x); false if D has a zero.
bool reduce(const sunindextype* p, const sunindextype* i, const double* x, SecondOrder& r) {
  const sunindextype h = r.h;
  std::fill(r.values.begin(), r.values.end(), 0.0);
  if (r.chain == nullptr) r.ad_pointers.assign(h + 1, 0);  // (counted below)
  for (sunindextype j = 0; j < h; ++j) {
    r.d[j] = x[r.diagonal[j]];
    r.e[j] = x[r.coupling[j]];
    if (r.d[j] == 0.0) return false;
    const double scale = -r.e[j] / r.d[j];
    if (r.chain != nullptr) {
      for (sunindextype k = p[j] + 1; k < p[j + 1]; ++k) {
        r.values[r.slot[k]] += x[k] * scale;
        r.ad_layout[r.chain->place(r.slot[k])] = x[k] / r.d[j];
      }
    } else {
      for (sunindextype k = p[j] + 1; k < p[j + 1]; ++k) {
        if (x[k] == 0.0) continue;
        r.values[r.slot[k]] += x[k] * scale;
        ++r.ad_pointers[i[k] - h + 1];
      }
    }
    for (sunindextype k = p[h + j] + 1; k < p[h + j + 1]; ++k) r.values[r.slot[k]] += x[k];
  }
  if (r.chain != nullptr) {
    r.chain->coupled_blocks(r.ad_layout.data(), r.ad_coupled);
    return true;
  }
  // A D^-1 by rows: the columns visited in ascending order land in ascending order.
  for (sunindextype row = 0; row < h; ++row) r.ad_pointers[row + 1] += r.ad_pointers[row];
  r.ad_fill.assign(r.ad_pointers.begin(), r.ad_pointers.end() - 1);
  r.ad_columns.resize(r.ad_pointers[h]);
  r.ad_values.resize(r.ad_pointers[h]);
  for (sunindextype j = 0; j < h; ++j) {
    for (sunindextype k = p[j] + 1; k < p[j + 1]; ++k) {
      if (x[k] == 0.0) continue;
      const sunindextype at = r.ad_fill[i[k] - h]++;
      r.ad_columns[at] = j;
      r.ad_values[at] = x[k] / r.d[j];
    }
  }
  return true;
}

KluContent* content(SUNLinearSolver s) { return static_cast<KluContent*>(s->content); }

SUNLinearSolver_Type get_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID get_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int initialize(SUNLinearSolver s) {
  content(s)->last_flag = 0;  // keeps the analysis: see the header
  return 0;
}

bool same_pattern(const KluContent& c, sunindextype n, const sunindextype* p,
                  const sunindextype* i) {
  return c.analysed && c.pointers.size() == static_cast<std::size_t>(n + 1) &&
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
    c.reduced = second_order_form(n, p, i, c.schur);
    c.chain_form =
        c.chain_allowed &&
        (c.reduced ? c.chain.analyse(c.schur.h, c.schur.pointers.data(), c.schur.indices.data())
                   : c.chain.analyse(n, p, i));
    c.schur.chain = c.reduced && c.chain_form ? &c.chain : nullptr;
    c.schur.ad_layout.assign(c.schur.chain != nullptr ? c.chain.layout_size() : 0, 0.0);
    c.pointers.assign(p, p + n + 1);
    c.indices.assign(i, i + p[n]);
    c.analysed = true;
  }
  // The matrix factorised: S or J itself.
  const sunindextype fn = c.reduced ? c.schur.h : n;
  sunindextype* fp = p;
  sunindextype* fi = i;
  double* fx = x;
  if (c.reduced) {
    if (!reduce(p, i, x, c.schur)) return c.last_flag = SUNLS_PACKAGE_FAIL_REC;
    fp = c.schur.pointers.data();
    fi = c.schur.indices.data();
    fx = c.schur.values.data();
  }
  c.chained = c.chain_form && c.chain.factor(fx);
  if (c.chained) {
    ++c.chain_setups;
    return c.last_flag = 0;
  }
  if (c.symbolic == nullptr) {
    c.symbolic = klu_l_analyze(fn, fp, fi, &c.common);
    if (c.symbolic == nullptr) return c.last_flag = SUNLS_PACKAGE_FAIL_UNREC;
  }
  if (c.numeric != nullptr && klu_l_refactor(fp, fi, fx, c.symbolic, c.numeric, &c.common) &&
      klu_l_rcond(c.symbolic, c.numeric, &c.common) && c.common.rcond >= kRefactorRcond) {
    return c.last_flag = 0;
  }
  c.clear_numeric();
  c.numeric = klu_l_factor(fp, fi, fx, c.symbolic, &c.common);
  if (c.numeric == nullptr) {
    // A singular iteration matrix: IDA may recover with a smaller step.
    return c.last_flag =
               c.common.status == KLU_SINGULAR ? SUNLS_PACKAGE_FAIL_REC : SUNLS_PACKAGE_FAIL_UNREC;
  }
  return c.last_flag = 0;
}

int solve(SUNLinearSolver s, SUNMatrix a, N_Vector x, N_Vector b, sunrealtype /*tol*/) {
  KluContent& c = *content(s);
  if (!c.chained && c.numeric == nullptr) return c.last_flag = SUNLS_PACKAGE_FAIL_UNREC;
  const sunindextype n = SUNSparseMatrix_Columns(a);
  double* xd = N_VGetArrayPointer(x);
  const double* bd = N_VGetArrayPointer(b);
  if (!c.reduced) {
    if (xd != bd) std::copy(bd, bd + n, xd);
    if (c.chained) {
      c.chain.solve(xd);
    } else if (!klu_l_solve(c.symbolic, c.numeric, n, 1, xd, &c.common)) {
      return c.last_flag = SUNLS_PACKAGE_FAIL_REC;
    }
    return c.last_flag = 0;
  }
  // S x2 = b2 - A D^-1 b1 (A D^-1 of the last setup), x1 = D^-1 (b1 - E x2).
  SecondOrder& r = c.schur;
  const sunindextype h = r.h;
  double* rhs = r.work.data();
  if (r.chain != nullptr) {
    std::copy(bd + h, bd + 2 * h, rhs);
    r.chain->multiply_subtract(r.ad_layout.data(), r.ad_coupled, bd, rhs);
  } else {
    for (sunindextype row = 0; row < h; ++row) {
      double sum = bd[h + row];  // minus the row's terms in ascending column order
      for (sunindextype k = r.ad_pointers[row]; k < r.ad_pointers[row + 1]; ++k) {
        sum -= r.ad_values[k] * bd[r.ad_columns[k]];
      }
      rhs[row] = sum;
    }
  }
  if (c.chained) {
    c.chain.solve(rhs);
  } else if (!klu_l_solve(c.symbolic, c.numeric, h, 1, rhs, &c.common)) {
    return c.last_flag = SUNLS_PACKAGE_FAIL_REC;
  }
  for (sunindextype j = 0; j < h; ++j) xd[j] = (bd[j] - r.e[j] * rhs[j]) / r.d[j];
  std::copy(rhs, rhs + h, xd + h);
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

bool klu_solver_reduced(SUNLinearSolver s) { return content(s)->reduced; }

bool klu_solver_chained(SUNLinearSolver s) { return content(s)->chained; }

long klu_solver_chain_setups(SUNLinearSolver s) { return content(s)->chain_setups; }

SUNLinearSolver make_klu_solver(SUNContext ctx, bool chain) {
  SUNLinearSolver s = SUNLinSolNewEmpty(ctx);
  if (s == nullptr) return nullptr;
  auto* c = new (std::nothrow) KluContent;
  if (c == nullptr || !klu_l_defaults(&c->common)) {
    delete c;
    SUNLinSolFreeEmpty(s);
    return nullptr;
  }
  c->chain_allowed = chain;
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
