#include "dense_lu.hpp"

#include <omp.h>

#include <Eigen/LU>

#ifdef EIGEN_USE_BLAS
// OpenBLAS's own thread count (its pthread build keeps a pool of its own).
extern "C" {
int openblas_get_num_threads(void);
void openblas_set_num_threads(int num_threads);
}
#endif

namespace beltcore::acoustics_detail {
namespace {

// Sets the threads of the calling thread's OpenMP regions (Eigen's own kernels) and of
// OpenBLAS for a scope, and restores them after; 0 leaves both as they are.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads) : threads_(threads) {
    if (threads_ <= 0) return;
    omp_before_ = omp_get_max_threads();
    omp_set_num_threads(threads_);
#ifdef EIGEN_USE_BLAS
    blas_before_ = openblas_get_num_threads();
    openblas_set_num_threads(threads_);
#endif
  }
  ~ThreadLimit() {
    if (threads_ <= 0) return;
    omp_set_num_threads(omp_before_);
#ifdef EIGEN_USE_BLAS
    openblas_set_num_threads(blas_before_);
#endif
  }
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;

 private:
  int threads_;
  int omp_before_ = 0;
  int blas_before_ = 0;
};

}  // namespace

struct DenseLu::Impl {
  Eigen::MatrixXcd factors;
  Eigen::PartialPivLU<Eigen::Ref<Eigen::MatrixXcd>> lu;
  explicit Impl(Eigen::MatrixXcd&& matrix) : factors(std::move(matrix)), lu(factors) {}
};

DenseLu::DenseLu(Eigen::MatrixXcd&& matrix, int threads) {
  const ThreadLimit limit(threads);
  impl_ = std::make_unique<Impl>(std::move(matrix));
}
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
