#pragma once
/// A SUNDIALS direct linear solver on KLU that keeps its symbolic analysis (the fill-
/// reducing ordering) for as long as the matrix pattern stays the same.
///
/// SUNDIALS' own KLU module discards the analysis in SUNLinSolInitialize, which IDA calls
/// after every IDAReInit. The engine re-initialises IDA at every contact event, thousands
/// of times per simulated second, so that analysis (COLAMD, block triangular form) would
/// dominate the run. Here an unchanged pattern is only refactorised; a changed pattern is
/// analysed again, and a refactorisation whose pivots degrade (KLU's reciprocal pivot
/// estimate below 1e-10) is redone with fresh partial pivoting.
///
/// An iteration matrix of second-order form, J = [[D, E], [A, B]] with D and E diagonal
/// (IDA's on a mechanical system y = [q, u], F = [q' - u, M u' - f]: D = cj I, E = -I,
/// A = -df/dq, B = cj M - df/du), is not factorised whole: J x = b is solved exactly
/// through its Schur complement S = B - A D^-1 E = cj M - df/du - df/dq / cj, of half the
/// size and about half the non-zeros: S x2 = b2 - A D^-1 b1, x1 = D^-1 (b1 - E x2).
///
/// A matrix factorised (S, or J itself) whose pattern has the chain form of
/// chain_factor.hpp (the tooth chain's) is factorised by 3 x 3 blocks instead, and A D^-1
/// is then kept in the same block layout; KLU analyses such a pattern only if a block
/// factorisation is refused (a pivot block singular or nearly so).

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>

namespace beltcore {

/// Creates the solver (owned by the caller: free with SUNLinSolFree). Returns nullptr if
/// out of memory. With `chain`, a matrix (J, or S above) of the chain form of
/// chain_factor.hpp is factorised by blocks, with KLU only where that factorisation
/// refuses a pivot.
SUNLinearSolver make_klu_solver(SUNContext ctx, bool chain = true);

/// Whether the solver's last setup factorised the Schur complement of a second-order
/// iteration matrix (see above) rather than the matrix itself.
bool klu_solver_reduced(SUNLinearSolver s);

/// Whether the solver's last setup was the chain factorisation (rather than KLU's).
bool klu_solver_chained(SUNLinearSolver s);

/// Setups factorised by chain blocks since the solver was made.
long klu_solver_chain_setups(SUNLinearSolver s);

}  // namespace beltcore
