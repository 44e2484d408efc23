#pragma once
/// Direct factorisation of a sparse matrix shaped like a chain of planar bodies: blocks of
/// three unknowns (a body's x, y, rotation), each block coupled only to itself and to
/// the blocks before and after it in the unknowns' order, the last block possibly coupled
/// to the first (a closed chain: a belt), plus a border of a few unknowns coupled to
/// any of them (pulleys, tensioner arms). The tooth chain's iteration matrix has this
/// form; KLU factorises it too, but as a general sparse matrix, at about seven
/// instructions per floating-point operation. Here the work is on 3 x 3 blocks.
///
/// With the chain's blocks T (block tridiagonal once a closed chain's first block has
/// joined the border), the border's rows C and columns B and its block Z:
///     [T B; C Z] [x; x_b] = [b; b_b]:
///     x_b = Z'^-1 (b_b - C T^-1 b),  Z' = Z - C T^-1 B,  x = T^-1 b - (T^-1 B) x_b.
/// T is factorised by block LU without pivoting between blocks (each pivot block, 3 x 3,
/// inverted whole), Z' by dense LU with partial pivoting. Without pivoting between blocks
/// the factorisation suits matrices whose pivot blocks dominate (the iteration matrix
/// cj M - df/du - df/dq / cj of a passive mechanical system); factor() refuses a pivot
/// block or Schur complement that is singular or nearly so, and the caller then
/// factorises the matrix otherwise.

#include <sundials/sundials_types.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <vector>

namespace beltcore {

class ChainFactor {
 public:
  /// Unknowns per block.
  static constexpr int kBlock = 3;
  /// The largest border (with a closed chain's first block) taken.
  static constexpr int kMaxBorder = 16;
  /// A column with more entries than this belongs to the border (a chain block's column
  /// has at most 3 kBlock chain entries and one per border row).
  static constexpr int kChainColumnEntries = 3 * kBlock + kMaxBorder;

  /// Analyses the pattern of an n x n matrix in compressed columns (pointers p, row
  /// indices i). True when it has the chain form (at least four chain blocks); then
  /// factor() and solve() may be called with values of this pattern.
  bool analyse(sunindextype n, const sunindextype* p, const sunindextype* i);
  /// Factorises the values x of the analysed pattern. False when a pivot block or the
  /// border's Schur complement is singular or nearly so (the factorisation is then
  /// unusable).
  bool factor(const double* x);
  /// Solves A x = b in place (length n) with the last factorisation that succeeded (in the
  /// factorisation's own work vectors: not const, not to be called concurrently).
  void solve(double* b);

  /// Another matrix of the analysed pattern laid out by chain blocks: layout_size()
  /// values, entry e (of the pattern's compressed columns) at place(e), zero elsewhere.
  std::size_t layout_size() const { return values_.size(); }
  int place(sunindextype e) const { return destination_[e]; }
  /// The chain blocks of such a matrix M with a non-zero in the border's rows or columns
  /// (ascending).
  void coupled_blocks(const double* m, std::vector<int>& blocks) const;
  /// y -= M x for such a matrix M whose coupled blocks are `coupled` (x, y of length n,
  /// distinct), in the same work vectors as solve().
  void multiply_subtract(const double* m, const std::vector<int>& coupled, const double* x,
                         double* y);

  /// Chain blocks and border unknowns of the analysed pattern.
  int blocks() const { return blocks_; }
  int border() const { return border_; }

 private:
  // T^-1 applied in place to v (3 blocks_ values, the chain's unknowns in order).
  void chain_solve(double* v) const;
  // border -= C chain for a matrix in the layout (chain: 3 blocks_ values in chain
  // order; border: border_ values), over its coupled blocks.
  void subtract_border_rows(const double* m, const std::vector<int>& coupled, const double* chain,
                            double* border) const;

  int blocks_ = 0, border_ = 0;
  std::vector<int> chain_unknowns_;   // (3 blocks) the unknown of each chain place
  std::vector<int> border_unknowns_;  // (border) the unknown of each border place
  std::vector<int> destination_;      // (entries) each entry's place in values_
  // The matrix's values: per chain block its own block D, the block L to the one before
  // and U to the one after (3 x 3 each, column-major); then B (3 blocks x border) and C
  // (stored transposed, 3 blocks x border), then Z (border x border), all column-major.
  // Places outside the pattern stay zero.
  std::vector<double> values_;
  std::size_t b_at_ = 0, c_at_ = 0, z_at_ = 0;
  // The factorisation: per block the inverse pivot block P^-1 and G = P^-1 U; T^-1 B
  // (3 blocks x border); the LU of the border's Schur complement; the coupled blocks.
  std::vector<double> inverse_, g_;
  std::vector<int> coupled_;
  Eigen::MatrixXd tb_, schur_;
  Eigen::PartialPivLU<Eigen::MatrixXd> border_lu_;
  // Work vectors of solve() and multiply_subtract(), sized by analyse().
  Eigen::VectorXd work_, border_work_, product_;
};

}  // namespace beltcore
