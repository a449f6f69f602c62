#pragma once
// Regularised (nonlocal) softening at the FE's Gauss points
// (`Materials/<m>/Softening length`, doc/theory.md 5.3): after an increment
// (RITSS) or a time step (dynamic run-out) has converged with the local
// increments dxi of SPEC 4, each Gauss point's xi takes instead
//
//   xi = xi_n + max(0, (1 - m) dxi + m sum_q w V_q dxi_q / sum_q w V_q),
//   w = exp(-(r/l)^2),
//
// the same Gaussian average as the MPM's (NonlocalAverage, on bins of l/8
// over the Gauss points of the mesh at the start of the increment, V_q their
// J x W, each shared bilinearly among the four nearest bins: Gauss points
// of a regular mesh fall off the bin centres in a repeating pattern). As in
// the MPM the stress of the increment was returned with the local dxi; the
// strength of the next increment takes D(xi) of the averaged one (the FE's
// softening is explicit in xi already: an increment's strength is that of
// its converged start).
//
// FE sources only (deal.II).

#include <geompm/mpm/nonlocal_average.h>

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace geompm
{
  /// Replaces trial[k][xi] = state[k][xi] + dxi_k by the nonlocal update
  /// above, k = cell index x n_q + q; @p length l (> 0), @p weight m.
  template <std::size_t N>
  void nonlocal_softening_update(const dealii::Mapping<2> &mapping,
                                 const dealii::DoFHandler<2> &dof,
                                 const dealii::Quadrature<2> &quadrature,
                                 const std::vector<std::array<double, N>> &state,
                                 std::vector<std::array<double, N>> &trial, const unsigned xi,
                                 const double length, const double weight)
  {
    using namespace dealii;
    const unsigned    nq = quadrature.size();
    const std::size_t n  = state.size();
    if (n == 0)
      return;
    std::vector<double>        x(n), y(n), V(n), dxi(n), avg(n, 0.);
    std::vector<unsigned char> member(n, 1);
    FEValues<2> fev(mapping, dof.get_fe(), quadrature, update_quadrature_points | update_JxW_values);
    double      x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto &cell : dof.active_cell_iterators())
      {
        fev.reinit(cell);
        for (unsigned q = 0; q < nq; ++q)
          {
            const std::size_t k = cell->active_cell_index() * nq + q;
            const Point<2>    p = fev.quadrature_point(q);
            x[k]                = p[0];
            y[k]                = p[1];
            V[k]                = fev.JxW(q);
            dxi[k]              = trial[k][xi] - state[k][xi];
            x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]);
            y0 = std::min(y0, p[1]), y1 = std::max(y1, p[1]);
          }
      }
    // bins of l/8 over the Gauss points' box (bilinear deposit and read-back
    // widen the kernel by 1 % in variance; the bins cost nothing beside the
    // Newton solves)
    const double   bin = 0.125 * length;
    const unsigned nx  = unsigned(std::ceil((x1 - x0) / bin)) + 1;
    const unsigned ny  = unsigned(std::ceil((y1 - y0) / bin)) + 1;
    NonlocalAverage average(x0 - 0.5 * bin, y0 - 0.5 * bin, bin, nx, ny, length,
                            NonlocalAverage::Deposit::bilinear);
    average.average(n, x.data(), y.data(), V.data(), dxi.data(), member.data(), avg.data());
    for (std::size_t k = 0; k < n; ++k)
      trial[k][xi] = state[k][xi] + std::max(0., (1. - weight) * dxi[k] + weight * avg[k]);
  }
} // namespace geompm
