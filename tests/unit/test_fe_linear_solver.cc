// The FE linear solvers (SPEC 5): deal.II's UMFPACK and the Trilinos
// wrappers (Amesos KLU, ML AMG + GMRES) solve the same P2 elasticity
// system to the same answer.
#include <geompm/fe/linear_solver.h>

#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>

#include <gtest/gtest.h>

using namespace dealii;

// Plane-strain elasticity (G = 1, nu = 0.3) plus a small mass term (so no
// Dirichlet constraints are needed) on P2 triangles, loaded by a body
// force: the three solvers agree to 1e-7 relative (GMRES to 1e-10 of |b|).
TEST(FeLinearSolver, UmfpackKluAndAmgAgree)
{
  Triangulation<2> tria;
  GridGenerator::subdivided_hyper_rectangle_with_simplices(tria, {8, 8}, Point<2>(0, 0),
                                                           Point<2>(1, 1));
  const FESystem<2> fe(FE_SimplexP<2>(2), 2);
  DoFHandler<2>     dof(tria);
  dof.distribute_dofs(fe);
  DynamicSparsityPattern dsp(dof.n_dofs());
  DoFTools::make_sparsity_pattern(dof, dsp);
  SparsityPattern pattern;
  pattern.copy_from(dsp);
  SparseMatrix<double> A(pattern);
  Vector<double>       b(dof.n_dofs());

  const MappingFE<2>  mapping(FE_SimplexP<2>(1));
  const QGaussSimplex<2> quadrature(3);
  FEValues<2> fev(mapping, fe, quadrature, update_gradients | update_values | update_JxW_values |
                                             update_quadrature_points);
  const FEValuesExtractors::Vector disp(0);
  const double                     G = 1, lambda = 2 * G * 0.3 / (1 - 2 * 0.3);
  std::vector<types::global_dof_index> local(fe.n_dofs_per_cell());
  FullMatrix<double> cell_A(fe.n_dofs_per_cell(), fe.n_dofs_per_cell());
  Vector<double>     cell_b(fe.n_dofs_per_cell());
  for (const auto &cell : dof.active_cell_iterators())
    {
      fev.reinit(cell);
      cell_A = 0;
      cell_b = 0;
      for (unsigned q = 0; q < quadrature.size(); ++q)
        for (unsigned i = 0; i < fe.n_dofs_per_cell(); ++i)
          {
            const auto ei = fev[disp].symmetric_gradient(i, q);
            const auto vi = fev[disp].value(i, q);
            for (unsigned j = 0; j < fe.n_dofs_per_cell(); ++j)
              {
                const auto ej = fev[disp].symmetric_gradient(j, q);
                cell_A(i, j) += (2 * G * (ei * ej) + lambda * trace(ei) * trace(ej) +
                                 1e-2 * vi * fev[disp].value(j, q)) *
                                fev.JxW(q);
              }
            const Point<2> x = fev.quadrature_point(q);
            cell_b(i) += (vi[0] * x[1] - vi[1] * (1 + x[0])) * fev.JxW(q);
          }
      cell->get_dof_indices(local);
      for (unsigned i = 0; i < local.size(); ++i)
        {
          b(local[i]) += cell_b(i);
          for (unsigned j = 0; j < local.size(); ++j)
            A.add(local[i], local[j], cell_A(i, j));
        }
    }

  Vector<double> reference(b.size());
  {
    geompm::LinearSolver umfpack("UMFPACK", 1e-12);
    umfpack.factorise(A, dof);
    umfpack.solve(reference, b);
  }
  Vector<double> r(b.size());
  A.vmult(r, reference);
  r -= b;
  EXPECT_LT(r.l2_norm(), 1e-10 * b.l2_norm());
  for (const char *kind : {"KLU", "AMG"})
    {
      geompm::LinearSolver solver(kind, 1e-10);
      solver.factorise(A, dof);
      Vector<double> x(b.size());
      solver.solve(x, b);
      x -= reference;
      EXPECT_LT(x.l2_norm(), 1e-7 * reference.l2_norm()) << kind;
      if (std::string(kind) == "AMG")
        EXPECT_GT(solver.krylov_iterations(), 0u);
    }
  EXPECT_THROW(geompm::LinearSolver("PARDISO", 1e-12), std::invalid_argument);
}
