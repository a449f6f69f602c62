// Nonlocal Gaussian average on cell bins (see nonlocal_average.h).

#include <geompm/mpm/nonlocal_average.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace geompm
{
  namespace
  {
    /// Reach of the truncated kernel in lengths: w(3 l) = exp(-9) = 1.2e-4.
    constexpr double reach = 3.;
  } // namespace

  NonlocalAverage::NonlocalAverage(const double x0, const double y0, const double cell,
                                   const unsigned nx, const unsigned ny, const double length,
                                   const Deposit deposit)
    : x0_(x0)
    , y0_(y0)
    , deposit_(deposit)
  {
    if (!(cell > 0) || nx == 0 || ny == 0)
      throw std::invalid_argument("NonlocalAverage: empty grid");
    if (!(length >= cell))
      throw std::invalid_argument("the softening length (" + std::to_string(length) +
                                  " m) must be at least the cell size (" +
                                  std::to_string(cell) +
                                  " m): a shorter kernel does not reach the next cell");
    // bins of k x k cells, k = max(1, floor(l / (4 h))): at most l/4 wide,
    // so the cost per step does not grow as h falls below l/4 (the
    // bilinear deposit's caller picks its bins: k = 1)
    const unsigned k =
      deposit == Deposit::bilinear ?
        1u :
        std::max(1u, unsigned(std::floor(length / (4. * cell) + 1e-9)));
    h_               = k * cell;
    nx_              = (nx + k - 1) / k;
    ny_              = (ny + k - 1) / k;
    const unsigned taps = unsigned(std::ceil(reach * length / h_));
    weights_.resize(taps + 1);
    for (unsigned t = 0; t <= taps; ++t)
      {
        const double r = t * h_ / length;
        weights_[t]    = std::exp(-r * r);
      }
    const std::size_t n = std::size_t(nx_) * ny_;
    num_.assign(n, 0.);
    den_.assign(n, 0.);
    tmp_num_.assign(n, 0.);
    tmp_den_.assign(n, 0.);
  }

  std::size_t NonlocalAverage::bin(const double x, const double y) const
  {
    const long i = std::clamp(long(std::floor((x - x0_) / h_)), 0L, long(nx_) - 1);
    const long j = std::clamp(long(std::floor((y - y0_) / h_)), 0L, long(ny_) - 1);
    return std::size_t(j) * nx_ + std::size_t(i);
  }

  void NonlocalAverage::bilinear(const double x, const double y, long &i0, long &j0, double &tx,
                                 double &ty) const
  {
    const double u = (x - x0_) / h_ - 0.5, v = (y - y0_) / h_ - 0.5;
    i0 = long(std::floor(u)), j0 = long(std::floor(v));
    tx = u - i0, ty = v - j0;
    if (i0 < 0)
      i0 = 0, tx = 0;
    if (i0 >= long(nx_) - 1)
      i0 = long(nx_) - 1, tx = 0;
    if (j0 < 0)
      j0 = 0, ty = 0;
    if (j0 >= long(ny_) - 1)
      j0 = long(ny_) - 1, ty = 0;
  }

  void NonlocalAverage::average(const std::size_t n, const double *x, const double *y,
                                const double *V, const double *f, const unsigned char *member,
                                double *out, const ParallelFor &parallel)
  {
    const auto for_range = [&](const std::size_t count,
                               const std::function<void(std::size_t, std::size_t)> &body) {
      if (parallel)
        parallel(count, body);
      else
        body(0, count);
    };
    // 1. bin sums of V f and V; bounding boxes of the material's bins (R)
    //    and of the bins holding an f != 0 (S)
    long ri0 = nx_, ri1 = -1, rj0 = ny_, rj1 = -1;
    long si0 = nx_, si1 = -1, sj0 = ny_, sj1 = -1;
    for (std::size_t p = 0; p < n; ++p)
      {
        if (!member[p])
          continue;
        out[p] = 0;
        if (!(V[p] > 0))
          continue;
        // the bins [i, i + di] x [j, j + dj] that take the point, weights wx, wy
        long   i, j, di = 0, dj = 0;
        double wx[2] = {1, 0}, wy[2] = {1, 0};
        if (deposit_ == Deposit::nearest_bin)
          {
            const std::size_t b = bin(x[p], y[p]);
            i = long(b % nx_), j = long(b / nx_);
          }
        else
          {
            double tx, ty;
            bilinear(x[p], y[p], i, j, tx, ty);
            wx[0] = 1 - tx, wx[1] = tx, wy[0] = 1 - ty, wy[1] = ty;
            di = tx > 0, dj = ty > 0;
          }
        for (long b = 0; b <= dj; ++b)
          for (long a = 0; a <= di; ++a)
            {
              const std::size_t c = std::size_t(j + b) * nx_ + std::size_t(i + a);
              den_[c] += wx[a] * wy[b] * V[p];
              if (f[p] != 0)
                num_[c] += wx[a] * wy[b] * V[p] * f[p];
            }
        ri0 = std::min(ri0, i), ri1 = std::max(ri1, i + di);
        rj0 = std::min(rj0, j), rj1 = std::max(rj1, j + dj);
        if (f[p] != 0)
          {
            si0 = std::min(si0, i), si1 = std::max(si1, i + di);
            sj0 = std::min(sj0, j), sj1 = std::max(sj1, j + dj);
          }
      }
    if (si1 < 0) // nothing to spread
      {
        for (long j = rj0; j <= rj1; ++j)
          std::fill(&den_[std::size_t(j) * nx_ + ri0], &den_[std::size_t(j) * nx_ + ri1] + 1, 0.);
        return;
      }
    const long K = long(weights_.size()) - 1;
    // 2. the output box O: bins within K + 1 of S (the bilinear read-back of
    //    a point within K of S takes bins one further), inside the grid
    const long oi0 = std::max(0L, si0 - K - 1), oi1 = std::min(long(nx_) - 1, si1 + K + 1);
    const long oj0 = std::max(0L, sj0 - K - 1), oj1 = std::min(long(ny_) - 1, sj1 + K + 1);
    // rows the y pass reads: O's rows within K, where there is material
    const long tj0 = std::max(rj0, oj0 - K), tj1 = std::min(rj1, oj1 + K);
    // 3. x pass over those rows (inputs are zero outside R)
    const auto x_pass_row = [&](const long j) {
      const double *bn = &num_[std::size_t(j) * nx_], *bd = &den_[std::size_t(j) * nx_];
      double *      tn = &tmp_num_[std::size_t(j) * nx_], *td = &tmp_den_[std::size_t(j) * nx_];
      for (long i = oi0; i <= oi1; ++i)
        {
          const long lo = std::max(ri0, i - K), hi = std::min(ri1, i + K);
          double     sn = 0, sd = 0;
          for (long q = lo; q <= hi; ++q)
            {
              const double w = weights_[std::size_t(std::abs(q - i))];
              sn += w * bn[q];
              sd += w * bd[q];
            }
          tn[i] = sn;
          td[i] = sd;
        }
    };
    for_range(std::size_t(std::max(0L, tj1 - tj0 + 1)), [&](std::size_t b, std::size_t e) {
      for (long j = tj0 + long(b); j < tj0 + long(e); ++j)
        x_pass_row(j);
    });
    // 4. the bin sums are not read again: clear them, and write the y pass
    //    (the convolution) into the same arrays over O
    for (long j = rj0; j <= rj1; ++j)
      {
        std::fill(&num_[std::size_t(j) * nx_ + ri0], &num_[std::size_t(j) * nx_ + ri1] + 1, 0.);
        std::fill(&den_[std::size_t(j) * nx_ + ri0], &den_[std::size_t(j) * nx_ + ri1] + 1, 0.);
      }
    const auto y_pass_row = [&](const long j) {
      const long lo = std::max(tj0, j - K), hi = std::min(tj1, j + K);
      for (long i = oi0; i <= oi1; ++i)
        {
          double sn = 0, sd = 0;
          for (long q = lo; q <= hi; ++q)
            {
              const double w = weights_[std::size_t(std::abs(q - j))];
              sn += w * tmp_num_[std::size_t(q) * nx_ + i];
              sd += w * tmp_den_[std::size_t(q) * nx_ + i];
            }
          num_[std::size_t(j) * nx_ + i] = sn;
          den_[std::size_t(j) * nx_ + i] = sd;
        }
    };
    for_range(std::size_t(oj1 - oj0 + 1), [&](std::size_t b, std::size_t e) {
      for (long j = oj0 + long(b); j < oj0 + long(e); ++j)
        y_pass_row(j);
    });
    // 5. read back at the points within K of S: bilinear in the bin centres
    const auto read_back = [&](const std::size_t p) {
      if (!member[p] || !(V[p] > 0))
        return;
      const double u = (x[p] - x0_) / h_ - 0.5, v = (y[p] - y0_) / h_ - 0.5;
      const long   ib = std::clamp(long(std::floor(u + 0.5)), 0L, long(nx_) - 1);
      const long   jb = std::clamp(long(std::floor(v + 0.5)), 0L, long(ny_) - 1);
      if (ib < si0 - K || ib > si1 + K || jb < sj0 - K || jb > sj1 + K)
        return;
      long   i0, j0;
      double tx, ty;
      bilinear(x[p], y[p], i0, j0, tx, ty);
      const long   i1 = std::min(i0 + 1, long(nx_) - 1), j1 = std::min(j0 + 1, long(ny_) - 1);
      const double w00 = (1 - tx) * (1 - ty), w10 = tx * (1 - ty), w01 = (1 - tx) * ty,
                   w11 = tx * ty;
      const std::size_t b00 = std::size_t(j0) * nx_ + i0, b10 = std::size_t(j0) * nx_ + i1,
                        b01 = std::size_t(j1) * nx_ + i0, b11 = std::size_t(j1) * nx_ + i1;
      const double sn = w00 * num_[b00] + w10 * num_[b10] + w01 * num_[b01] + w11 * num_[b11];
      const double sd = w00 * den_[b00] + w10 * den_[b10] + w01 * den_[b01] + w11 * den_[b11];
      out[p]          = sd > 0 ? sn / sd : 0.;
    };
    for_range(n, [&](std::size_t first, std::size_t last) {
      for (std::size_t p = first; p < last; ++p)
        read_back(p);
    });
    // 6. clear the convolution (O box) and the x pass (its rows) for the next call
    for (long j = oj0; j <= oj1; ++j)
      {
        std::fill(&num_[std::size_t(j) * nx_ + oi0], &num_[std::size_t(j) * nx_ + oi1] + 1, 0.);
        std::fill(&den_[std::size_t(j) * nx_ + oi0], &den_[std::size_t(j) * nx_ + oi1] + 1, 0.);
      }
    for (long j = tj0; j <= tj1; ++j)
      {
        std::fill(&tmp_num_[std::size_t(j) * nx_ + oi0],
                  &tmp_num_[std::size_t(j) * nx_ + oi1] + 1, 0.);
        std::fill(&tmp_den_[std::size_t(j) * nx_ + oi0],
                  &tmp_den_[std::size_t(j) * nx_ + oi1] + 1, 0.);
      }
  }
} // namespace geompm
