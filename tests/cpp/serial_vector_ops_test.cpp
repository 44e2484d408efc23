// The compiled vector and matrix kernels against SUNDIALS' own serial operations: every
// result must be bit-identical (the engine's runs depend on it), for the special
// coefficients SUNDIALS branches on and for aliased outputs.
#include "serial_vector_ops.hpp"

#include <gtest/gtest.h>
#include <sundials/sundials_config.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <cstring>
#include <memory>
#include <random>
#include <vector>

namespace beltcore {
namespace {

constexpr sunindextype kLength = 1031;

struct Context {
#if SUNDIALS_VERSION_MAJOR >= 7
  Context() { SUNContext_Create(SUN_COMM_NULL, &ctx); }
#else
  Context() { SUNContext_Create(nullptr, &ctx); }
#endif
  ~Context() { SUNContext_Free(&ctx); }
  SUNContext ctx = nullptr;
};

struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
using Vector = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;

// Two families of vectors with the same contents: SUNDIALS' operations and the kernels.
class Kernels : public ::testing::Test {
 protected:
  void SetUp() override {
    reference_.reset(N_VNew_Serial(kLength, context_.ctx));
    ASSERT_EQ(N_VEnableFusedOps_Serial(reference_.get(), SUNTRUE), 0);
    compiled_.reset(N_VNew_Serial(kLength, context_.ctx));
    ASSERT_EQ(install_serial_vector_kernels(compiled_.get()), 0);
    std::mt19937_64 random(12);
    std::uniform_real_distribution<double> value(-3.0, 3.0);
    for (int k = 0; k < kVectors; ++k) {
      ref_[k].reset(N_VClone(reference_.get()));
      own_[k].reset(N_VClone(compiled_.get()));
      for (sunindextype i = 0; i < kLength; ++i) {
        // Some exact zeros and ones, and a mask-like vector (k == 3: 0 or 1).
        double v = value(random);
        if (i % 17 == 0) v = 0.0;
        if (k == 3) v = i % 3 == 0 ? 0.0 : 1.0;
        if (k == 4) v = std::abs(v) + 0.5;  // weights, divisors
        NV_Ith_S(ref_[k].get(), i) = NV_Ith_S(own_[k].get(), i) = v;
      }
    }
  }
  N_Vector ref(int k) { return ref_[k].get(); }
  N_Vector own(int k) { return own_[k].get(); }
  // Bitwise equality of vector k of both families.
  void expect_same(int k, const char* what) {
    EXPECT_EQ(std::memcmp(N_VGetArrayPointer(ref(k)), N_VGetArrayPointer(own(k)),
                          sizeof(double) * kLength),
              0)
        << what;
  }
  static constexpr int kVectors = 8;
  Context context_;
  Vector reference_, compiled_;
  Vector ref_[kVectors], own_[kVectors];
};

TEST_F(Kernels, LinearSumsAreBitIdenticalForEveryCoefficientCase) {
  const double cases[][2] = {{1, 1},    {1, -1},    {-1, 1},    {-1, -1},     {1, 0.37},
                             {0.37, 1}, {-1, 0.37}, {0.37, -1}, {0.37, 0.37}, {0.37, -0.37},
                             {0, 0.37}, {0.37, 0},  {0, 0},     {0.21, -1.7}};
  for (const auto& c : cases) {
    // Distinct output, then output aliasing y and x (IDA's in-place updates).
    N_VLinearSum(c[0], ref(0), c[1], ref(1), ref(5));
    N_VLinearSum(c[0], own(0), c[1], own(1), own(5));
    expect_same(5, "z = a x + b y");
    N_VLinearSum(c[0], ref(0), c[1], ref(5), ref(5));
    N_VLinearSum(c[0], own(0), c[1], own(5), own(5));
    expect_same(5, "y = a x + b y");
    N_VLinearSum(c[0], ref(5), c[1], ref(1), ref(5));
    N_VLinearSum(c[0], own(5), c[1], own(1), own(5));
    expect_same(5, "x = a x + b y");
  }
}

TEST_F(Kernels, ElementwiseOperationsAreBitIdentical) {
  for (const double c : {1.0, -1.0, 0.0, 0.37}) {
    N_VScale(c, ref(0), ref(5));
    N_VScale(c, own(0), own(5));
    expect_same(5, "scale");
    N_VScale(c, ref(5), ref(5));
    N_VScale(c, own(5), own(5));
    expect_same(5, "scale in place");
    N_VAddConst(ref(0), c, ref(6));
    N_VAddConst(own(0), c, own(6));
    expect_same(6, "add constant");
    N_VConst(c, ref(7));
    N_VConst(c, own(7));
    expect_same(7, "constant");
  }
  N_VProd(ref(0), ref(1), ref(5));
  N_VProd(own(0), own(1), own(5));
  expect_same(5, "product");
  N_VDiv(ref(0), ref(4), ref(5));
  N_VDiv(own(0), own(4), own(5));
  expect_same(5, "quotient");
  N_VAbs(ref(0), ref(5));
  N_VAbs(own(0), own(5));
  expect_same(5, "absolute value");
  N_VInv(ref(4), ref(5));
  N_VInv(own(4), own(5));
  expect_same(5, "inverse");
}

TEST_F(Kernels, NormsAndReductionsAreBitIdentical) {
  EXPECT_EQ(N_VWrmsNorm(ref(0), ref(4)), N_VWrmsNorm(own(0), own(4)));
  EXPECT_EQ(N_VWrmsNormMask(ref(0), ref(4), ref(3)), N_VWrmsNormMask(own(0), own(4), own(3)));
  EXPECT_EQ(N_VMaxNorm(ref(0)), N_VMaxNorm(own(0)));
  EXPECT_EQ(N_VMin(ref(1)), N_VMin(own(1)));
  EXPECT_EQ(N_VWSqrSumLocal(ref(0), ref(4)), N_VWSqrSumLocal(own(0), own(4)));
  EXPECT_EQ(N_VWSqrSumMaskLocal(ref(0), ref(4), ref(3)),
            N_VWSqrSumMaskLocal(own(0), own(4), own(3)));
  // A zero vector's norm is 0 (SUNDIALS' square root of a non-positive sum).
  N_VConst(0.0, own(7));
  EXPECT_EQ(N_VWrmsNorm(own(7), own(4)), 0.0);
}

TEST_F(Kernels, FusedAndArrayOperationsAreBitIdentical) {
  // Linear combinations of 1, 2, 3 and 4 vectors, into a distinct output and in place
  // into the first vector (with and without its coefficient 1).
  for (int count = 1; count <= 4; ++count) {
    for (const double first : {1.0, 0.6}) {
      double c[4] = {first, -0.4, 1.7, 0.25};
      N_Vector xr[4] = {ref(0), ref(1), ref(2), ref(4)}, xo[4] = {own(0), own(1), own(2), own(4)};
      N_VLinearCombination(count, c, xr, ref(5));
      N_VLinearCombination(count, c, xo, own(5));
      expect_same(5, "linear combination");
      xr[0] = ref(5);
      xo[0] = own(5);
      N_VLinearCombination(count, c, xr, ref(5));
      N_VLinearCombination(count, c, xo, own(5));
      expect_same(5, "linear combination in place");
    }
  }
  double a[3] = {0.3, -1.1, 2.0};
  for (int count = 1; count <= 3; ++count) {
    N_Vector yr[3] = {ref(1), ref(2), ref(4)}, yo[3] = {own(1), own(2), own(4)};
    N_Vector zr[3] = {ref(5), ref(6), ref(7)}, zo[3] = {own(5), own(6), own(7)};
    N_VScaleAddMulti(count, a, ref(0), yr, zr);
    N_VScaleAddMulti(count, a, own(0), yo, zo);
    for (int k = 5; k < 5 + count; ++k) expect_same(k, "scale-add multi");
    N_VScaleAddMulti(count, a, ref(0), zr, zr);
    N_VScaleAddMulti(count, a, own(0), zo, zo);
    for (int k = 5; k < 5 + count; ++k) expect_same(k, "scale-add multi in place");
    N_VLinearSumVectorArray(count, 0.37, yr, 0.37, zr, zr);
    N_VLinearSumVectorArray(count, 0.37, yo, 0.37, zo, zo);
    for (int k = 5; k < 5 + count; ++k) expect_same(k, "linear sum array");
    N_VScaleVectorArray(count, a, yr, zr);
    N_VScaleVectorArray(count, a, yo, zo);
    for (int k = 5; k < 5 + count; ++k) expect_same(k, "scale array");
    double nr[3], no[3], mr[3], mo[3];
    N_Vector wr[3] = {ref(4), ref(4), ref(4)}, wo[3] = {own(4), own(4), own(4)};
    N_VWrmsNormVectorArray(count, yr, wr, nr);
    N_VWrmsNormVectorArray(count, yo, wo, no);
    N_VWrmsNormMaskVectorArray(count, yr, wr, ref(3), mr);
    N_VWrmsNormMaskVectorArray(count, yo, wo, own(3), mo);
    for (int k = 0; k < count; ++k) {
      EXPECT_EQ(nr[k], no[k]) << "norm array " << k;
      EXPECT_EQ(mr[k], mo[k]) << "masked norm array " << k;
    }
    N_VConstVectorArray(count, -2.5, zr);
    N_VConstVectorArray(count, -2.5, zo);
    for (int k = 5; k < 5 + count; ++k) expect_same(k, "constant array");
  }
}

TEST_F(Kernels, ClonesKeepTheKernels) {
  Vector clone(N_VClone(compiled_.get()));
  EXPECT_EQ(clone->ops->nvwrmsnorm, compiled_->ops->nvwrmsnorm);
  EXPECT_NE(clone->ops->nvwrmsnorm, reference_->ops->nvwrmsnorm);
}

TEST(SparseKernels, ZeroEmptiesTheMatrixAsSundialsDoes) {
  Context context;
  SUNMatrix reference = SUNSparseMatrix(4, 4, 6, CSC_MAT, context.ctx);
  SUNMatrix compiled = SUNSparseMatrix(4, 4, 6, CSC_MAT, context.ctx);
  install_sparse_matrix_kernels(compiled);
  for (SUNMatrix m : {reference, compiled}) {
    for (int k = 0; k < 6; ++k) {
      SUNSparseMatrix_Data(m)[k] = 1.5 + k;
      SUNSparseMatrix_IndexValues(m)[k] = k % 4;
    }
    for (int k = 0; k <= 4; ++k) SUNSparseMatrix_IndexPointers(m)[k] = k;
    ASSERT_EQ(SUNMatZero(m), 0);
  }
  EXPECT_EQ(std::memcmp(SUNSparseMatrix_Data(reference), SUNSparseMatrix_Data(compiled),
                        6 * sizeof(double)),
            0);
  EXPECT_EQ(std::memcmp(SUNSparseMatrix_IndexValues(reference),
                        SUNSparseMatrix_IndexValues(compiled), 6 * sizeof(sunindextype)),
            0);
  EXPECT_EQ(std::memcmp(SUNSparseMatrix_IndexPointers(reference),
                        SUNSparseMatrix_IndexPointers(compiled), 5 * sizeof(sunindextype)),
            0);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(SUNSparseMatrix_Data(compiled)[k], 0.0);
  SUNMatDestroy(reference);
  SUNMatDestroy(compiled);
}

}  // namespace
}  // namespace beltcore
