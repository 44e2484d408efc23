#include "dense_lu.hpp"

#include <Eigen/LU>

namespace beltcore::acoustics_detail {

struct DenseLu::Impl {
  Eigen::MatrixXcd factors;
  Eigen::PartialPivLU<Eigen::Ref<Eigen::MatrixXcd>> lu;
  explicit Impl(Eigen::MatrixXcd&& matrix) : factors(std::move(matrix)), lu(factors) {}
};

DenseLu::DenseLu(Eigen::MatrixXcd&& matrix) : impl_(std::make_unique<Impl>(std::move(matrix))) {}
DenseLu::~DenseLu() = default;
DenseLu::DenseLu(DenseLu&&) noexcept = default;
DenseLu& DenseLu::operator=(DenseLu&&) noexcept = default;

Eigen::VectorXcd DenseLu::solve(const Eigen::VectorXcd& b) const { return impl_->lu.solve(b); }

Eigen::VectorXcd DenseLu::multiply(const Eigen::MatrixXcd& m, const Eigen::VectorXcd& b) {
  return m * b;
}

bool DenseLu::uses_blas() {
#ifdef EIGEN_USE_BLAS
  return true;
#else
  return false;
#endif
}

}  // namespace beltcore::acoustics_detail
