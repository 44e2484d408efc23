// The KLU linear solver against dense LU on random sparse matrices: of the second-order
// form [[D, E], [A, B]] (solved through its Schur complement) and without it; of the
// chain form of chain_factor.hpp (factorised by blocks) and without it.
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
// the last on J itself), checks whether it took the Schur route and the chain
// factorisation, and returns max |x - x_dense| / max |x_dense|.
double solve_error(const Eigen::SparseMatrix<double, Eigen::ColMajor, sunindextype>& j,
                   const Eigen::VectorXd& b, int setups, bool reduced, bool chained = false) {
  Context c;
  const auto n = static_cast<sunindextype>(j.rows());
  SUNMatrix a = SUNSparseMatrix(n, n, j.nonZeros(), CSC_MAT, c.ctx);
  std::copy(j.outerIndexPtr(), j.outerIndexPtr() + n + 1, SUNSparseMatrix_IndexPointers(a));
  std::copy(j.innerIndexPtr(), j.innerIndexPtr() + j.nonZeros(), SUNSparseMatrix_IndexValues(a));
  SUNLinearSolver s = make_klu_solver(c.ctx, true);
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
  EXPECT_EQ(klu_solver_chained(s), chained);
  EXPECT_EQ(klu_solver_chain_setups(s), chained ? setups : 0);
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

// A chain of `bodies` blocks of three unknowns (x, y, rotation: the rotation's row and
// column scaled by 1e-2, as a moment arm does) coupled to their neighbours (the last to
// the first if `closed`), and `border` unknowns coupled to a run of bodies each (a pulley
// and its wrap), with explicit zeros elsewhere on the border (teeth out of touch). With
// `cj`, the second-order form [[cj I, -I], [K, cj M + C]] whose Schur complement is such
// a chain; without (cj = 0), the chain matrix itself.
Eigen::SparseMatrix<double, Eigen::ColMajor, sunindextype> chain_matrix(int bodies, int border,
                                                                        bool closed, double cj) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int h = 3 * bodies + border;
  const auto scale = [&](int k) { return k < 3 * bodies && k % 3 == 2 ? 1e-2 : 1.0; };
  std::vector<Eigen::Triplet<double>> k_entries, c_entries;  // (stiffness, damping) in S's places
  auto couple = [&](int r, int c, double value) {
    k_entries.emplace_back(r, c, 1e4 * value * scale(r) * scale(c));
    c_entries.emplace_back(r, c, 10.0 * u(rng) * scale(r) * scale(c));
  };
  for (int i = 0; i < bodies; ++i) {
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) couple(3 * i + a, 3 * i + b, (a == b ? 8.0 : 0.0) + u(rng));
    }
    for (int d : {-1, 1}) {
      const int k = i + d;
      if (!closed && (k < 0 || k >= bodies)) continue;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) couple(3 * i + a, 3 * ((k + bodies) % bodies) + b, u(rng));
      }
    }
  }
  for (int p = 0; p < border; ++p) {
    const int q = 3 * bodies + p;
    couple(q, q, 10.0 * bodies);
    for (int i = 0; i < bodies; ++i) {
      const bool touching = (i + 2 * p) % bodies < bodies / 3;
      for (int a = 0; a < 3; ++a) {
        couple(3 * i + a, q, touching ? u(rng) : 0.0);
        couple(q, 3 * i + a, touching ? u(rng) : 0.0);
      }
    }
  }
  std::vector<Eigen::Triplet<double>> t;
  if (cj == 0.0) {
    t = k_entries;
  } else {
    for (int i = 0; i < h; ++i) {
      t.emplace_back(i, i, cj);
      t.emplace_back(i, h + i, -1.0);
      t.emplace_back(h + i, h + i, cj * scale(i) * scale(i) * 1e-3);
    }
    for (const auto& e : k_entries) t.emplace_back(h + e.row(), e.col(), e.value());
    for (const auto& e : c_entries) t.emplace_back(h + e.row(), h + e.col(), e.value());
  }
  const int n = cj == 0.0 ? h : 2 * h;
  Eigen::SparseMatrix<double, Eigen::ColMajor, sunindextype> j(n, n);
  j.setFromTriplets(t.begin(), t.end());
  j.makeCompressed();
  return j;
}

TEST(KluSolver, ChainMatricesFactorisedByBlocks) {
  for (const bool closed : {true, false}) {
    for (const int border : {0, 4}) {
      const auto j = chain_matrix(30, border, closed, 0.0);
      Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(j.rows(), -1.0, 2.0);
      // The same rounding bound as KLU's above: block elimination of a matrix whose
      // pivot blocks dominate.
      EXPECT_LT(solve_error(j, b, 1, false, true), 1e-10) << closed << " " << border;
      EXPECT_LT(solve_error(j, b, 3, false, true), 1e-10) << closed << " " << border;
    }
  }
}

TEST(KluSolver, ChainSchurComplementsFactorisedByBlocks) {
  for (double cj : {1e3, 1e6}) {
    const auto j = chain_matrix(30, 3, true, cj);
    Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(j.rows(), -1.0, 2.0);
    EXPECT_LT(solve_error(j, b, 1, true, true), 1e-10) << "cj " << cj;
    EXPECT_LT(solve_error(j, b, 3, true, true), 1e-10) << "refactorised, cj " << cj;
  }
}

TEST(KluSolver, SingularPivotBlockLeftToKlu) {
  // The first body's own block zero, its coupling to the second the identity: the matrix
  // is regular ([[0, I], [I, D]] has determinant -1 in the leading pair), the first pivot
  // block singular. KLU, with partial pivoting, factorises it.
  auto j = chain_matrix(30, 2, false, 0.0);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 6; ++b) {
      j.coeffRef(a, b) = b == a + 3 ? 1e4 : 0.0;
      j.coeffRef(b, a) = b == a + 3 ? 1e4 : 0.0;
    }
  }
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(j.rows(), -1.0, 2.0);
  EXPECT_LT(solve_error(j, b, 1, false, false), 1e-10);
}

TEST(KluSolver, ChainPatternsOnly) {
  // Bodies two apart coupled: not a chain.
  auto j = chain_matrix(30, 2, false, 0.0);
  j.coeffRef(0, 6) = 1.0;
  j.coeffRef(6, 0) = 1.0;
  j.makeCompressed();
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(j.rows(), -1.0, 2.0);
  EXPECT_LT(solve_error(j, b, 1, false, false), 1e-10);
}

}  // namespace
}  // namespace beltcore
