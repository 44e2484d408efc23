#include "beltcore/integrator/chain_factor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace beltcore {

namespace {

using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;

// A pivot block P is refused when |det P| is below this fraction of the product of its
// column norms (Hadamard's bound on |det P|: the ratio is 1 for orthogonal columns, 0 for
// a singular block, and does not change when a column is scaled).
constexpr double kPivotRatio = 1e-12;
// The border's Schur complement is refused below this reciprocal condition estimate.
constexpr double kBorderRcond = 1e-14;

}  // namespace

bool ChainFactor::analyse(sunindextype n, const sunindextype* p, const sunindextype* i) {
  blocks_ = border_ = 0;
  if (n < 5 * kBlock) return false;
  std::vector<int> chain, border;
  for (sunindextype j = 0; j < n; ++j) {
    (p[j + 1] - p[j] > kChainColumnEntries ? border : chain).push_back(static_cast<int>(j));
  }
  if (border.size() > static_cast<std::size_t>(kMaxBorder) || chain.size() % kBlock != 0) {
    return false;
  }
  const int count = static_cast<int>(chain.size()) / kBlock;
  if (count < 5) return false;
  // Each chain entry within a block or between neighbours; a closed chain's first and
  // last blocks are neighbours too.
  std::vector<int> place(n, -1);
  for (std::size_t k = 0; k < chain.size(); ++k) place[chain[k]] = static_cast<int>(k);
  bool closed = false;
  for (sunindextype j = 0; j < n; ++j) {
    for (sunindextype e = p[j]; e < p[j + 1]; ++e) {
      if (i[e] < 0 || i[e] >= n) return false;
      if (place[i[e]] < 0 || place[j] < 0) continue;
      const int apart = std::abs(place[i[e]] / kBlock - place[j] / kBlock);
      if (apart == count - 1) {
        closed = true;
      } else if (apart > 1) {
        return false;
      }
    }
  }
  // A closed chain is opened by moving its first block to the border.
  const int first = closed ? 1 : 0;
  if (closed) {
    if (border.size() + kBlock > static_cast<std::size_t>(kMaxBorder)) return false;
    border.insert(border.end(), chain.begin(), chain.begin() + kBlock);
  }
  const int blocks = count - first;
  const int m = static_cast<int>(border.size());
  chain_unknowns_.assign(chain.begin() + first * kBlock, chain.end());
  border_unknowns_ = border;
  // Every unknown's block (-1: the border) and place in it (or in the border).
  std::vector<int> block(n, -1), slot(n, 0);
  for (int k = 0; k < blocks * kBlock; ++k) {
    block[chain_unknowns_[k]] = k / kBlock;
    slot[chain_unknowns_[k]] = k % kBlock;
  }
  for (int b = 0; b < m; ++b) slot[border[b]] = b;
  blocks_ = blocks;
  border_ = m;
  const int nn = kBlock * kBlock, rows = blocks * kBlock;
  b_at_ = static_cast<std::size_t>(blocks) * 3 * nn;
  c_at_ = b_at_ + static_cast<std::size_t>(rows) * m;
  z_at_ = c_at_ + static_cast<std::size_t>(m) * rows;
  destination_.resize(p[n]);
  for (sunindextype j = 0; j < n; ++j) {
    for (sunindextype e = p[j]; e < p[j + 1]; ++e) {
      const int r = static_cast<int>(i[e]);
      const int br = block[r], bc = block[j];
      const int sr = slot[r], sc = slot[j];
      std::size_t at = 0;
      if (br >= 0 && bc >= 0) {
        const int part = br == bc ? 0 : br == bc + 1 ? 1 : br + 1 == bc ? 2 : -1;
        if (part < 0) {
          blocks_ = border_ = 0;
          return false;
        }
        at = static_cast<std::size_t>(br) * 3 * nn + part * nn + sr + kBlock * sc;
      } else if (br >= 0) {
        at = b_at_ + br * kBlock + sr + static_cast<std::size_t>(rows) * sc;
      } else if (bc >= 0) {
        at = c_at_ + bc * kBlock + sc + static_cast<std::size_t>(rows) * sr;
      } else {
        at = z_at_ + sr + static_cast<std::size_t>(m) * sc;
      }
      destination_[e] = static_cast<int>(at);
    }
  }
  values_.assign(z_at_ + static_cast<std::size_t>(m) * m, 0.0);
  inverse_.assign(static_cast<std::size_t>(blocks) * nn, 0.0);
  g_.assign(inverse_.size(), 0.0);
  tb_.setZero(rows, m);
  schur_.setZero(m, m);
  work_.setZero(rows);
  border_work_.setZero(m);
  product_.setZero(rows + m);
  return true;
}

bool ChainFactor::factor(const double* x) {
  const int nb = blocks_, m = border_, nn = kBlock * kBlock, rows = nb * kBlock;
  // (The places outside the pattern are zero from the analysis on.)
  for (std::size_t e = 0; e < destination_.size(); ++e) values_[destination_[e]] = x[e];
  // Block LU of T: pivot blocks P_k = D_k - L_k G_{k-1}, G_k = P_k^-1 U_k.
  Matrix3 pivot;
  for (int k = 0; k < nb; ++k) {
    const double* a = values_.data() + static_cast<std::size_t>(k) * 3 * nn;
    pivot = Eigen::Map<const Matrix3>(a);
    if (k > 0) {
      pivot.noalias() -=
          Eigen::Map<const Matrix3>(a + nn) * Eigen::Map<const Matrix3>(g_.data() + (k - 1) * nn);
    }
    const double det = pivot.determinant();
    const double bound = pivot.col(0).norm() * pivot.col(1).norm() * pivot.col(2).norm();
    if (!(std::abs(det) > kPivotRatio * bound)) return false;
    Eigen::Map<Matrix3> inverse(inverse_.data() + k * nn);
    inverse = pivot.inverse();
    if (k + 1 < nb) {
      Eigen::Map<Matrix3>(g_.data() + k * nn).noalias() =
          inverse * Eigen::Map<const Matrix3>(a + 2 * nn);
    }
  }
  if (m == 0) return true;
  coupled_blocks(values_.data(), coupled_);
  // T^-1 B column by column, and the border's Schur complement Z - C T^-1 B.
  tb_ = Eigen::Map<const Eigen::MatrixXd>(values_.data() + b_at_, rows, m);
  for (int j = 0; j < m; ++j) chain_solve(tb_.col(j).data());
  schur_ = Eigen::Map<const Eigen::MatrixXd>(values_.data() + z_at_, m, m);
  schur_.noalias() -=
      Eigen::Map<const Eigen::MatrixXd>(values_.data() + c_at_, rows, m).transpose() * tb_;
  border_lu_.compute(schur_);
  return border_lu_.rcond() > kBorderRcond;
}

void ChainFactor::chain_solve(double* v) const {
  const int nb = blocks_, nn = kBlock * kBlock;
  // Forward P_k v_k = b_k - L_k v_{k-1}, backward v_k -= G_k v_{k+1}.
  Vector3 r;
  for (int k = 0; k < nb; ++k) {
    Eigen::Map<Vector3> vk(v + k * kBlock);
    r = vk;
    if (k > 0) {
      r.noalias() -=
          Eigen::Map<const Matrix3>(values_.data() + static_cast<std::size_t>(k) * 3 * nn + nn) *
          Eigen::Map<const Vector3>(v + (k - 1) * kBlock);
    }
    vk.noalias() = Eigen::Map<const Matrix3>(inverse_.data() + k * nn) * r;
  }
  for (int k = nb - 2; k >= 0; --k) {
    Eigen::Map<Vector3>(v + k * kBlock).noalias() -=
        Eigen::Map<const Matrix3>(g_.data() + k * nn) *
        Eigen::Map<const Vector3>(v + (k + 1) * kBlock);
  }
}

void ChainFactor::solve(double* b) {
  const int m = border_, rows = blocks_ * kBlock;
  for (int k = 0; k < rows; ++k) work_[k] = b[chain_unknowns_[k]];
  chain_solve(work_.data());
  if (m > 0) {
    // x_b = Z'^-1 (b_b - C T^-1 b), x = T^-1 b - (T^-1 B) x_b.
    for (int j = 0; j < m; ++j) border_work_[j] = b[border_unknowns_[j]];
    subtract_border_rows(values_.data(), coupled_, work_.data(), border_work_.data());
    const Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxBorder, 1> xb =
        border_lu_.solve(border_work_);
    work_.noalias() -= tb_ * xb;
    for (int j = 0; j < m; ++j) b[border_unknowns_[j]] = xb[j];
  }
  for (int k = 0; k < rows; ++k) b[chain_unknowns_[k]] = work_[k];
}

void ChainFactor::coupled_blocks(const double* mv, std::vector<int>& blocks) const {
  const int rows = blocks_ * kBlock;
  blocks.clear();
  for (int k = 0; k < blocks_; ++k) {
    bool any = false;
    for (int j = 0; j < border_ && !any; ++j) {
      for (int s = 0; s < kBlock; ++s) {
        const std::size_t at = static_cast<std::size_t>(rows) * j + k * kBlock + s;
        any |= mv[b_at_ + at] != 0.0 || mv[c_at_ + at] != 0.0;
      }
    }
    if (any) blocks.push_back(k);
  }
}

void ChainFactor::subtract_border_rows(const double* mv, const std::vector<int>& coupled,
                                       const double* chain, double* border) const {
  // border -= C chain over the coupled blocks (C stored transposed, 3 blocks x border).
  const int rows = blocks_ * kBlock;
  for (const int k : coupled) {
    const double* v = chain + k * kBlock;
    for (int j = 0; j < border_; ++j) {
      const double* c = mv + c_at_ + static_cast<std::size_t>(rows) * j + k * kBlock;
      border[j] -= c[0] * v[0] + c[1] * v[1] + c[2] * v[2];
    }
  }
}

void ChainFactor::multiply_subtract(const double* mv, const std::vector<int>& coupled,
                                    const double* x, double* y) {
  const int nb = blocks_, m = border_, nn = kBlock * kBlock, rows = nb * kBlock;
  // x by chain places then border places; M x in the same order.
  double* xs = product_.data();
  for (int k = 0; k < rows; ++k) xs[k] = x[chain_unknowns_[k]];
  for (int j = 0; j < m; ++j) xs[rows + j] = x[border_unknowns_[j]];
  for (int k = 0; k < nb; ++k) {
    const double* a = mv + static_cast<std::size_t>(k) * 3 * nn;
    Vector3 sum = Eigen::Map<const Matrix3>(a) * Eigen::Map<const Vector3>(xs + k * kBlock);
    if (k > 0) {
      sum.noalias() +=
          Eigen::Map<const Matrix3>(a + nn) * Eigen::Map<const Vector3>(xs + (k - 1) * kBlock);
    }
    if (k + 1 < nb) {
      sum.noalias() +=
          Eigen::Map<const Matrix3>(a + 2 * nn) * Eigen::Map<const Vector3>(xs + (k + 1) * kBlock);
    }
    const int* unknowns = chain_unknowns_.data() + k * kBlock;
    for (int s = 0; s < kBlock; ++s) y[unknowns[s]] -= sum[s];
  }
  if (m == 0) return;
  // The border's columns and rows, over the coupled blocks alone.
  const double* xb = xs + rows;
  for (const int k : coupled) {
    const int* unknowns = chain_unknowns_.data() + k * kBlock;
    for (int s = 0; s < kBlock; ++s) {
      double sum = 0.0;
      for (int j = 0; j < m; ++j)
        sum += mv[b_at_ + static_cast<std::size_t>(rows) * j + k * kBlock + s] * xb[j];
      y[unknowns[s]] -= sum;
    }
  }
  double border[kMaxBorder];
  for (int j = 0; j < m; ++j) {
    double sum = 0.0;
    for (int i = 0; i < m; ++i) sum += mv[z_at_ + static_cast<std::size_t>(m) * i + j] * xb[i];
    border[j] = -sum;
  }
  subtract_border_rows(mv, coupled, xs, border);
  for (int j = 0; j < m; ++j) y[border_unknowns_[j]] += border[j];
}

}  // namespace beltcore
