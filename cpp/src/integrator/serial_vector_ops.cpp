#include "serial_vector_ops.hpp"

#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>
#include <cmath>

namespace beltcore {

namespace {

// Each kernel is the serial vector's operation with the same per-element expression.
// The element-wise ones are also built for AVX2, chosen at load time where the processor
// has it: the same operations on each element (no fused multiply-add, no reordering), so
// the same bits, on twice the elements per instruction.
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define BELTCORE_ELEMENTWISE __attribute__((target_clones("avx2", "default")))
#else
#define BELTCORE_ELEMENTWISE
#endif

double* data(N_Vector v) { return NV_DATA_S(v); }
sunindextype length(N_Vector v) { return NV_LENGTH_S(v); }

// SUNDIALS' square root of a sum of squares: 0 for a non-positive argument.
double root(double x) { return x <= 0.0 ? 0.0 : std::sqrt(x); }

// z = a x + b y. SUNDIALS branches on a and b being +-1 (x + y, x - y, a x + y, ...);
// each of those gives the same bits as a x + b y (a product by +-1 is exact), except its
// scaled sum and difference for a = +-b, which it computes as a (x + y) and a (x - y).
BELTCORE_ELEMENTWISE void linear_sum(double a, N_Vector x, double b, N_Vector y, N_Vector z) {
  const double *xd = data(x), *yd = data(y);
  double* zd = data(z);
  const sunindextype n = length(x);
  const bool unit = a == 1.0 || a == -1.0;
  if (a == b && !unit) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] + yd[i]);
  } else if (a == -b && !unit) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] - yd[i]);
  } else {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
  }
}

void constant(double c, N_Vector z) { std::fill(data(z), data(z) + length(z), c); }

// z_i = f(x_i) and z_i = f(x_i, y_i), element by element (z may be x or y).
template <typename F>
void map(N_Vector x, N_Vector z, F f) {
  const double* xd = data(x);
  double* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = f(xd[i]);
}
template <typename F>
void map(N_Vector x, N_Vector y, N_Vector z, F f) {
  const double *xd = data(x), *yd = data(y);
  double* zd = data(z);
  for (sunindextype i = 0, n = length(x); i < n; ++i) zd[i] = f(xd[i], yd[i]);
}

void product(N_Vector x, N_Vector y, N_Vector z) {
  map(x, y, z, [](double a, double b) { return a * b; });
}
void quotient(N_Vector x, N_Vector y, N_Vector z) {
  map(x, y, z, [](double a, double b) { return a / b; });
}
// z = c x (SUNDIALS' copy and negation for c = +-1 are the same bits).
BELTCORE_ELEMENTWISE void scale(double c, N_Vector x, N_Vector z) {
  map(x, z, [c](double a) { return c * a; });
}
void absolute(N_Vector x, N_Vector z) {
  map(x, z, [](double a) { return std::abs(a); });
}
void inverse(N_Vector x, N_Vector z) {
  map(x, z, [](double a) { return 1.0 / a; });
}
void add_constant(N_Vector x, double b, N_Vector z) {
  map(x, z, [b](double a) { return a + b; });
}

double max_norm(N_Vector x) {
  const double* xd = data(x);
  double largest = 0.0;
  for (sunindextype i = 0, n = length(x); i < n; ++i) {
    if (std::abs(xd[i]) > largest) largest = std::abs(xd[i]);
  }
  return largest;
}

double minimum(N_Vector x) {
  const double* xd = data(x);
  double smallest = xd[0];
  for (sunindextype i = 1, n = length(x); i < n; ++i) {
    if (xd[i] < smallest) smallest = xd[i];
  }
  return smallest;
}

// Weighted sums of squares, summed in element order as SUNDIALS does.
double weighted_square_sum(N_Vector x, N_Vector w) {
  const double *xd = data(x), *wd = data(w);
  double sum = 0.0;
  for (sunindextype i = 0, n = length(x); i < n; ++i) {
    const double p = xd[i] * wd[i];
    sum += p * p;
  }
  return sum;
}

double weighted_square_sum_masked(N_Vector x, N_Vector w, N_Vector id) {
  const double *xd = data(x), *wd = data(w), *idd = data(id);
  double sum = 0.0;
  for (sunindextype i = 0, n = length(x); i < n; ++i) {
    if (idd[i] > 0.0) {
      const double p = xd[i] * wd[i];
      sum += p * p;
    }
  }
  return sum;
}

double wrms_norm(N_Vector x, N_Vector w) {
  return root(weighted_square_sum(x, w) / static_cast<double>(length(x)));
}

double wrms_norm_masked(N_Vector x, N_Vector w, N_Vector id) {
  return root(weighted_square_sum_masked(x, w, id) / static_cast<double>(length(x)));
}

// z = sum c_i X_i, accumulated vector by vector in SUNDIALS' order (X_0 == z updated in
// place).
BELTCORE_ELEMENTWISE int linear_combination(int count, double* c, N_Vector* X, N_Vector z) {
  if (count == 1) {
    scale(c[0], X[0], z);
    return 0;
  }
  if (count == 2) {
    linear_sum(c[0], X[0], c[1], X[1], z);
    return 0;
  }
  const sunindextype n = length(z);
  double* zd = data(z);
  if (X[0] == z) {
    if (c[0] != 1.0) {
      for (sunindextype j = 0; j < n; ++j) zd[j] *= c[0];
    }
  } else {
    const double* xd = data(X[0]);
    for (sunindextype j = 0; j < n; ++j) zd[j] = c[0] * xd[j];
  }
  for (int i = 1; i < count; ++i) {
    const double* xd = data(X[i]);
    for (sunindextype j = 0; j < n; ++j) zd[j] += c[i] * xd[j];
  }
  return 0;
}

// Z_i = a_i x + Y_i.
BELTCORE_ELEMENTWISE int scale_add_multi(int count, double* a, N_Vector x, N_Vector* Y,
                                         N_Vector* Z) {
  if (count == 1) {
    linear_sum(a[0], x, 1.0, Y[0], Z[0]);
    return 0;
  }
  const sunindextype n = length(x);
  const double* xd = data(x);
  for (int i = 0; i < count; ++i) {
    const double* yd = data(Y[i]);
    double* zd = data(Z[i]);
    for (sunindextype j = 0; j < n; ++j) zd[j] = a[i] * xd[j] + yd[j];
  }
  return 0;
}

int linear_sum_array(int count, double a, N_Vector* X, double b, N_Vector* Y, N_Vector* Z) {
  for (int i = 0; i < count; ++i) linear_sum(a, X[i], b, Y[i], Z[i]);
  return 0;
}

int scale_array(int count, double* c, N_Vector* X, N_Vector* Z) {
  for (int i = 0; i < count; ++i) scale(c[i], X[i], Z[i]);
  return 0;
}

int constant_array(int count, double c, N_Vector* Z) {
  for (int i = 0; i < count; ++i) constant(c, Z[i]);
  return 0;
}

int wrms_norm_array(int count, N_Vector* X, N_Vector* W, double* norms) {
  for (int i = 0; i < count; ++i) norms[i] = wrms_norm(X[i], W[i]);
  return 0;
}

int wrms_norm_masked_array(int count, N_Vector* X, N_Vector* W, N_Vector id, double* norms) {
  for (int i = 0; i < count; ++i) norms[i] = wrms_norm_masked(X[i], W[i], id);
  return 0;
}

// Empties the matrix as SUNDIALS' sparse zero does: values, row indices and column
// pointers all 0.
int zero_sparse(SUNMatrix m) {
  const sunindextype nnz = SUNSparseMatrix_NNZ(m), np = SUNSparseMatrix_NP(m);
  std::fill(SUNSparseMatrix_Data(m), SUNSparseMatrix_Data(m) + nnz, 0.0);
  std::fill(SUNSparseMatrix_IndexValues(m), SUNSparseMatrix_IndexValues(m) + nnz, 0);
  std::fill(SUNSparseMatrix_IndexPointers(m), SUNSparseMatrix_IndexPointers(m) + np + 1, 0);
  return 0;
}

// A matrix whose every value the Jacobian callback writes, on a pattern it wrote once:
// nothing to empty.
int keep_fixed_pattern(SUNMatrix /*m*/) { return 0; }

}  // namespace

int install_serial_vector_kernels(N_Vector v) {
  const int flag = N_VEnableFusedOps_Serial(v, SUNTRUE);
  if (flag != 0) return flag;
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = linear_sum;
  ops->nvconst = constant;
  ops->nvprod = product;
  ops->nvdiv = quotient;
  ops->nvscale = scale;
  ops->nvabs = absolute;
  ops->nvinv = inverse;
  ops->nvaddconst = add_constant;
  ops->nvmaxnorm = max_norm;
  ops->nvwrmsnorm = wrms_norm;
  ops->nvwrmsnormmask = wrms_norm_masked;
  ops->nvmin = minimum;
  ops->nvlinearcombination = linear_combination;
  ops->nvscaleaddmulti = scale_add_multi;
  ops->nvlinearsumvectorarray = linear_sum_array;
  ops->nvscalevectorarray = scale_array;
  ops->nvconstvectorarray = constant_array;
  ops->nvwrmsnormvectorarray = wrms_norm_array;
  ops->nvwrmsnormmaskvectorarray = wrms_norm_masked_array;
  ops->nvmaxnormlocal = max_norm;
  ops->nvminlocal = minimum;
  ops->nvwsqrsumlocal = weighted_square_sum;
  ops->nvwsqrsummasklocal = weighted_square_sum_masked;
  return 0;
}

void install_sparse_matrix_kernels(SUNMatrix m, bool fixed_pattern) {
  m->ops->zero = fixed_pattern ? keep_fixed_pattern : zero_sparse;
}

}  // namespace beltcore
