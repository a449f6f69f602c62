#pragma once
// Nonlocal (integral) average of a per-point field, for regularised
// strain softening (`Materials/<m>/Softening length`, doc/theory.md 5.3):
//
//   f_nl(x_p) = sum_q w(|x_p - x_q|) V_q f_q / sum_q w(|x_p - x_q|) V_q,
//   w(r) = exp(-(r/l)^2),
//
// the Gaussian weight of Galavi & Schweiger (2010) and of the nonlocal MPM
// of Gonzalez Acosta et al. (2024, Computers and Geotechnics 172, 106424).
// The sums run over the points of one material; the denominator normalises
// the weights where the kernel reaches past the soil's boundary.
//
// Implementation: V f and V are summed per bin of k x k cells of the
// background grid, k = max(1, floor(l/(4 h))) (bins of at most l/4 when
// l >= 4 h), the two bin fields are convolved with w, which is
// separable (exp(-(dx^2 + dy^2)/l^2) = exp(-dx^2/l^2) exp(-dy^2/l^2)), by one
// pass along x and one along y, truncated at 3 l (w = 1.2e-4), and read back
// at each point bilinearly from the bin centres. The cost per step is O(points
// + bins x taps), only over the bins within 3 l of a point with f != 0, not
// O(points x neighbours), and with 12-24 taps each side once l >= 4 h.
// Binning at a bin size b smears the kernel by about b/sqrt(12) (b = h for
// l < 8 h, <= l/4 beyond); the class requires l >= h.
//
// Plain C++ (no deal.II): the MPM solver includes it.

#include <cstddef>
#include <functional>
#include <vector>

namespace geompm
{
  class NonlocalAverage
  {
  public:
    /// How a point's V f and V enter the bins: all into the bin that holds
    /// it (the MPM's points, which sit symmetrically in their cells), or
    /// shared bilinearly among the four nearest bin centres (scattered
    /// points such as the FE's Gauss points: with the nearest bin, a
    /// regular mesh whose Gauss points fall off the bin centres in a
    /// repeating pattern biases the average by up to 5 % of its peak).
    enum class Deposit
    {
      nearest_bin,
      bilinear
    };

    /// Bins of a grid of @p nx x @p ny cells of size @p cell from
    /// (@p x0, @p y0); a Gaussian of length @p length (>= cell). With the
    /// nearest-bin deposit a bin merges k x k cells as above; with the
    /// bilinear one each cell is a bin (the caller sets their size: the
    /// deposit and the read-back each widen the kernel by a variance of
    /// cell^2/6 per direction, 1 % of l^2/2 at cell = l/8).
    NonlocalAverage(double x0, double y0, double cell, unsigned nx, unsigned ny, double length,
                    Deposit deposit = Deposit::nearest_bin);

    /// A parallel loop: calls body(begin, end) over chunks of [0, n).
    using ParallelFor =
      std::function<void(std::size_t n, const std::function<void(std::size_t, std::size_t)> &)>;

    /// out[p] = f_nl(x_p) for each point with member[p] != 0 (0 where no
    /// f != 0 lies within the kernel's reach; the others are not written).
    /// @p V the points' volumes, @p f the field (an increment per point).
    /// The passes over bin rows and points run through @p parallel (serial
    /// when empty); the bin sums are serial.
    void average(std::size_t n, const double *x, const double *y, const double *V,
                 const double *f, const unsigned char *member, double *out,
                 const ParallelFor &parallel = {});

    unsigned taps() const { return unsigned(weights_.size()) - 1; }
    double   bin_size() const { return h_; }

  private:
    double              x0_, y0_, h_; ///< origin, bin size (k cells)
    unsigned            nx_, ny_;
    Deposit             deposit_;
    std::vector<double> weights_;   ///< w(k h), k = 0 .. taps
    std::vector<double> num_, den_; ///< bin sums, then their convolution
    std::vector<double> tmp_num_, tmp_den_;

    std::size_t bin(const double x, const double y) const;
    /// The bin-centre cell (i0, j0) below-left of (x, y) and the bilinear
    /// fractions (tx, ty) to (i0 + 1, j0 + 1), both clamped at the edges
    /// (the read-back's and the bilinear deposit's stencil).
    void bilinear(double x, double y, long &i0, long &j0, double &tx, double &ty) const;
  };
} // namespace geompm
