// The KLU linear solver against dense LU on random sparse matrices: of the second-order
// form [[D, E], [A, B]] (solved through its Schur complement) and without it.
#include "klu_solver.hpp"

#include <gtest/gtest.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <random>
#include <vector>

namespace beltcore {
namespace {

struct Context {
  Context() {
#if SUNDIALS_VERSION_MAJOR >= 7
    SUNContext_Create(SUN_COMM_NULL, &ctx);
#else
    SUNContext_Create(nullptr, &ctx);
#endif
  }
  ~Context() { SUNContext_Free(&ctx); }
  SUNContext ctx = nullptr;
};

// Solves J x = b with the solver (after `setups` setups on scaled copies of the values,
// the last on J itself), checks whether it took the Schur route, and returns
// max |x - x_dense| / max |x_dense|.
double solve_error(const Eigen::SparseMatrix<double, Eigen::ColMajor, sunindextype>& j,
                   const Eigen::VectorXd& b, int setups, bool reduced) {
  Context c;
  const auto n = static_cast<sunindextype>(j.rows());
  SUNMatrix a = SUNSparseMatrix(n, n, j.nonZeros(), CSC_MAT, c.ctx);
  std::copy(j.outerIndexPtr(), j.outerIndexPtr() + n + 1, SUNSparseMatrix_IndexPointers(a));
  std::copy(j.innerIndexPtr(), j.innerIndexPtr() + j.nonZeros(), SUNSparseMatrix_IndexValues(a));
  SUNLinearSolver s = make_klu_solver(c.ctx);
  EXPECT_EQ(SUNLinSolInitialize(s), 0);
  for (int k = setups; k >= 1; --k) {
    for (sunindextype e = 0; e < j.nonZeros(); ++e) {
      SUNSparseMatrix_Data(a)[e] = j.valuePtr()[e] * (1.0 + 0.1 * (k - 1));
    }
    EXPECT_EQ(SUNLinSolSetup(s, a), 0);
  }
  N_Vector x = N_VNew_Serial(n, c.ctx), rhs = N_VNew_Serial(n, c.ctx);
  std::copy(b.data(), b.data() + n, N_VGetArrayPointer(rhs));
  EXPECT_EQ(klu_solver_reduced(s), reduced);
  EXPECT_EQ(SUNLinSolSolve(s, a, x, rhs, 0.0), 0);
  const Eigen::VectorXd exact = Eigen::MatrixXd(j).partialPivLu().solve(b);
  const Eigen::Map<Eigen::VectorXd> got(N_VGetArrayPointer(x), n);
  const double error = (got - exact).cwiseAbs().maxCoeff() / exact.cwiseAbs().maxCoeff();
  N_VDestroy(x);
  N_VDestroy(rhs);
  SUNLinSolFree(s);
  SUNMatDestroy(a);
  return error;
}

// [[cj I, -I], [K, cj M + C]] with a random sparse K, C (a chain's neighbours plus a
// few long couplings, and explicit zeros), or with one extra entry in the top block (not of the
// form).
Eigen::SparseMatrix<double, Eigen::ColMajor, sunindextype> iteration_matrix(int h, double cj,
                                                                            bool second_order) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, h - 1);
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < h; ++i) {
    t.emplace_back(i, i, cj);
    t.emplace_back(i, h + i, -1.0);
    t.emplace_back(h + i, h + i, cj * (1.0 + 0.5 * u(rng)) + 50.0);
    for (int d : {-1, 1}) {
      const int k = (i + d + h) % h;
      t.emplace_back(h + i, k, 1e4 * u(rng));
      t.emplace_back(h + i, h + k, 10.0 * u(rng));
    }
    t.emplace_back(h + i, pick(rng), 1e3 * u(rng));
    // Entries of the pattern that are zero now (a contact out of touch).
    t.emplace_back(h + i, (i + h / 2) % h, 0.0);
    t.emplace_back(h + i, h + (i + h / 2) % h, 0.0);
  }
  if (!second_order) t.emplace_back(0, h + 3, 0.5);
  Eigen::SparseMatrix<double, Eigen::ColMajor, sunindextype> j(2 * h, 2 * h);
  j.setFromTriplets(t.begin(), t.end());
  j.makeCompressed();
  return j;
}

TEST(KluSolver, SecondOrderFormSolvedThroughItsSchurComplement) {
  for (double cj : {1e3, 1e6}) {
    const auto j = iteration_matrix(60, cj, true);
    Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(j.rows(), -1.0, 2.0);
    // Rounding of a well-conditioned solve (cond(J) ~ 1e4 here): 1e-10 relative.
    EXPECT_LT(solve_error(j, b, 1, true), 1e-10) << "cj " << cj;
    EXPECT_LT(solve_error(j, b, 3, true), 1e-10) << "refactorised, cj " << cj;
  }
}

TEST(KluSolver, OtherMatricesSolvedWhole) {
  const auto j = iteration_matrix(60, 1e4, false);
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(j.rows(), -1.0, 2.0);
  EXPECT_LT(solve_error(j, b, 1, false), 1e-10);
  EXPECT_LT(solve_error(j, b, 3, false), 1e-10);
}

}  // namespace
}  // namespace beltcore
