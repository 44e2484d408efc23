#pragma once
/// Compiled-in kernels for the serial N_Vector and sparse SUNMatrix operations IDA spends
/// its own time in.
///
/// Debian 12's SUNDIALS 6.4 libraries are built without optimisation (-O0: every loop
/// keeps its counters and operands in memory), which makes a WRMS norm of a 1,300-long
/// vector take 10 us instead of about 1 us; IDA's vector work was then a quarter of an
/// engine run. These kernels compute the same operations, element by element in the same
/// order and with the same expressions as SUNDIALS' serial vector (the special cases of
/// its linear sums included), so results stay bit-identical; only the compiler's loop code
/// differs. They are installed in a vector's operation table, which IDA's clones copy.

#include <nvector/nvector_serial.h>
#include <sundials/sundials_matrix.h>

namespace beltcore {

/// Replaces the arithmetic operations of serial vector `v` (and of the vectors cloned
/// from it afterwards) by the compiled kernels, with the fused operations enabled.
/// Returns N_VEnableFusedOps_Serial's flag (0 on success).
int install_serial_vector_kernels(N_Vector v);

/// Replaces the zeroing of sparse matrix `m` (called before every Jacobian evaluation) by
/// a compiled kernel with the same effect or, with `fixed_pattern` (a Jacobian callback
/// that keeps the pattern it wrote once and writes every value at every call), by nothing.
void install_sparse_matrix_kernels(SUNMatrix m, bool fixed_pattern = false);

}  // namespace beltcore
