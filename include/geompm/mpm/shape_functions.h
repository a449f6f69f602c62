#pragma once
// 1D shape functions of the MPM background grid, in cell units
// (r = (x - x0)/h). 2D weights are tensor products S = Sx Sy,
// grad S = (Sx' Sy, Sx Sy') / h. Each kernel fills its stencil of nodes
// starting at the returned first node index.

#include <algorithm>
#include <cmath>

namespace geompm
{
  /// Classic linear hat functions: the two nodes of the cell.
  struct LinearShape
  {
    static constexpr int stencil = 2;
    /// S[k], dS[k] (derivative per cell unit) of node first + k.
    static inline int weights(const double r, const double /*lp*/, double S[2], double dS[2])
    {
      const int    first = static_cast<int>(std::floor(r));
      const double xi    = r - first; // in [0, 1)
      S[0]  = 1. - xi;
      S[1]  = xi;
      dS[0] = -1.;
      dS[1] = 1.;
      return first;
    }
  };

  /// uGIMP (Bardenhagen & Kober 2004) with fixed particle half-length
  /// lp = 1/(2 n_ppc) in cell units (SPEC 1 table with h = 1).
  struct GimpShape
  {
    static constexpr int stencil = 3;
    static inline double value(const double xi, const double lp)
    {
      const double a = std::abs(xi);
      if (a < lp)
        return 1. - (xi * xi + lp * lp) / (2. * lp);
      if (a < 1. - lp)
        return 1. - a;
      if (a < 1. + lp)
        {
          const double t = 1. + lp - a;
          return t * t / (4. * lp);
        }
      return 0.;
    }
    static inline double derivative(const double xi, const double lp)
    {
      const double a = std::abs(xi);
      const double s = xi < 0 ? -1. : 1.;
      if (a < lp)
        return -xi / lp;
      if (a < 1. - lp)
        return -s;
      if (a < 1. + lp)
        return -s * (1. + lp - a) / (2. * lp);
      return 0.;
    }
    /// Nodes nearest - 1 ... nearest + 1 (enough for lp <= 1/2), without
    /// branches: with xi = r - nearest in [-1/2, 1/2), the outer weights are
    /// the particle's average of the hat of the node beside it,
    /// S_{+1} = (max(0, xi + lp)^2 - max(0, xi - lp)^2) / (4 lp), and the
    /// mirror image for S_{-1}; the middle one is 1 - S_{-1} - S_{+1}
    /// (partition of unity). Equal to value() and derivative() above.
    static inline int weights(const double r, const double lp, double S[3], double dS[3])
    {
      const double nearest = std::floor(r + 0.5);
      const double xi      = r - nearest;
      const double inv2lp  = 0.5 / lp;
      const double up = std::max(0., xi + lp), wp = std::max(0., xi - lp);
      const double um = std::max(0., lp - xi), wm = std::max(0., -xi - lp);
      S[2]  = 0.5 * inv2lp * (up * up - wp * wp);
      S[0]  = 0.5 * inv2lp * (um * um - wm * wm);
      S[1]  = 1. - S[0] - S[2];
      dS[2] = inv2lp * (up - wp);
      dS[0] = -inv2lp * (um - wm);
      dS[1] = -(dS[0] + dS[2]);
      return static_cast<int>(nearest) - 1;
    }
  };
} // namespace geompm
