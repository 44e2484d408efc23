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

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>

namespace beltcore {

/// Creates the solver (owned by the caller: free with SUNLinSolFree). Returns nullptr if
/// out of memory.
SUNLinearSolver make_klu_solver(SUNContext ctx);

}  // namespace beltcore
