// Regularised softening at the FE's Gauss points (nonlocal_softening_update,
// doc/theory.md 5.3): the binned Gaussian average of the increments dxi over
// the Gauss points of a P2 triangle mesh keeps a uniform field, matches the
// brute-force sum over every pair of Gauss points, and takes the
// over-nonlocal weight as the MPM does.
#include <geompm/fe/nonlocal_softening.h>
#include <geompm/fe/return_mapping.h>

#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

using namespace dealii;

namespace
{
  constexpr std::size_t n_state = 3; // a state of three entries, xi the middle one
  using State                   = std::vector<std::array<double, n_state>>;

  struct Mesh
  {
    Triangulation<2>  tria;
    FESystem<2>       fe{FE_SimplexP<2>(2), 2};
    MappingFE<2>      mapping{FE_SimplexP<2>(1)};
    Quadrature<2>     quadrature = geompm::three_point_rule();
    DoFHandler<2>     dof;
    std::vector<Point<2>> x; // Gauss points, index cell x 3 + q
    std::vector<double>   V;

    /// 1 m x 0.6 m in n x 0.6 n squares of two triangles each
    explicit Mesh(const unsigned n)
    {
      GridGenerator::subdivided_hyper_rectangle_with_simplices(
        tria, {n, unsigned(0.6 * n)}, Point<2>(0, 0), Point<2>(1, 0.6));
      dof.reinit(tria);
      dof.distribute_dofs(fe);
      FEValues<2> fev(mapping, fe, quadrature, update_quadrature_points | update_JxW_values);
      x.resize(tria.n_active_cells() * 3);
      V.resize(x.size());
      for (const auto &cell : dof.active_cell_iterators())
        {
          fev.reinit(cell);
          for (unsigned q = 0; q < 3; ++q)
            {
              x[cell->active_cell_index() * 3 + q] = fev.quadrature_point(q);
              V[cell->active_cell_index() * 3 + q] = fev.JxW(q);
            }
        }
    }

    /// state xi_n = 0.1 and trial xi_n + dxi(x)
    template <class F>
    std::pair<State, State> states(F &&dxi) const
    {
      State s(x.size()), t(x.size());
      for (std::size_t k = 0; k < x.size(); ++k)
        {
          s[k] = {{7., 0.1, -3.}};
          t[k] = s[k];
          t[k][1] += dxi(x[k]);
        }
      return {s, t};
    }

    /// the untruncated, unbinned average sum w V dxi / sum w V at Gauss point k
    double brute_force(const State &s, const State &t, const std::size_t k, const double l) const
    {
      double num = 0, den = 0;
      for (std::size_t q = 0; q < x.size(); ++q)
        {
          const double r2 = x[k].distance_square(x[q]);
          const double w  = std::exp(-r2 / (l * l)) * V[q];
          num += w * (t[q][1] - s[q][1]);
          den += w;
        }
      return num / den;
    }
  };
} // namespace

// A uniform increment stays uniform, to the soil's edge (the denominator
// normalises the kernel that reaches past it); the other state is untouched.
TEST(FeNonlocal, UniformIncrementIsKept)
{
  const Mesh m(20);
  auto [s, t] = m.states([](const Point<2> &) { return 0.03; });
  geompm::nonlocal_softening_update(m.mapping, m.dof, m.quadrature, s, t, 1, 0.1, 1.);
  for (std::size_t k = 0; k < t.size(); ++k)
    {
      EXPECT_NEAR(t[k][1], 0.13, 1e-14) << k;
      EXPECT_EQ(t[k][0], 7.);
      EXPECT_EQ(t[k][2], -3.);
    }
}

// A band one element wide (the local law's band) spreads into the Gaussian
// of length l: the binned average matches the brute-force sum over all
// Gauss-point pairs within 1 % of its peak, for l of 2 and 4 elements, and
// the band's peak falls (the point of the regularisation). (The MPM's
// nearest-bin deposit with bins of l/4 misses by 4.4 % here: the mesh's
// Gauss points fall off the bin centres in a repeating pattern.)
TEST(FeNonlocal, BandMatchesTheBruteForceAverage)
{
  const Mesh m(40); // h = 0.025
  for (const double l : {0.05, 0.1})
    {
      auto [s, t] = m.states([](const Point<2> &p) {
        return std::abs(p[0] - 0.5 + 0.3 * (p[1] - 0.3)) < 0.0125 ? 1. : 0.;
      });
      const State local = t;
      geompm::nonlocal_softening_update(m.mapping, m.dof, m.quadrature, s, t, 1, l, 1.);
      double peak = 0, worst = 0;
      for (std::size_t k = 0; k < t.size(); ++k)
        {
          const double exact = m.brute_force(s, local, k, l);
          peak               = std::max(peak, exact);
          worst              = std::max(worst, std::abs(t[k][1] - s[k][1] - exact));
        }
      EXPECT_LT(worst, 0.01 * peak) << "l = " << l << ", peak " << peak;
      std::cout << "l = " << l << ": worst " << worst / peak * 100 << " % of the peak " << peak
                << "\n";
      EXPECT_LT(peak, 0.6) << "l = " << l; // the one-element band is spread
    }
}

// Over-nonlocal weight m: dxi = max(0, (1 - m) dxi_local + m dxi_nonlocal).
TEST(FeNonlocal, OverNonlocalWeight)
{
  const Mesh m(20);
  const auto dxi = [](const Point<2> &p) { return p[0] > 0.45 && p[0] < 0.55 ? 0.5 : 0.; };
  auto [s1, t1] = m.states(dxi);
  auto [s2, t2] = m.states(dxi);
  const State local = t1;
  geompm::nonlocal_softening_update(m.mapping, m.dof, m.quadrature, s1, t1, 1, 0.1, 1.);
  geompm::nonlocal_softening_update(m.mapping, m.dof, m.quadrature, s2, t2, 1, 0.1, 2.);
  unsigned clamped = 0;
  for (std::size_t k = 0; k < t1.size(); ++k)
    {
      const double d_loc = local[k][1] - s1[k][1], d_nl = t1[k][1] - s1[k][1];
      const double expect = 2 * d_nl - d_loc;
      EXPECT_NEAR(t2[k][1] - s2[k][1], std::max(0., expect), 1e-12) << k;
      clamped += expect < 0;
    }
  EXPECT_GT(clamped, 0u); // inside the band 2 nl - local < 0: the clamp acts
}
