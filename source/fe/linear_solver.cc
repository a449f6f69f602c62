#include <geompm/fe/linear_solver.h>

#include <deal.II/base/index_set.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/component_mask.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_solver.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>

#include <mpi.h>

#include <cstdlib>
#include <stdexcept>

namespace geompm
{
  using namespace dealii;

  namespace
  {
    /// Trilinos' Epetra objects need MPI; a geompm run is one process, so
    /// MPI is started here on first use (unless the caller has) and
    /// finalised at exit.
    void ensure_mpi()
    {
      int started = 0;
      MPI_Initialized(&started);
      if (started)
        return;
      int argc = 0;
      char **argv = nullptr;
      MPI_Init(&argc, &argv);
      std::atexit([] {
        int finalised = 0;
        MPI_Finalized(&finalised);
        if (!finalised)
          MPI_Finalize();
      });
    }
  } // namespace

  struct LinearSolver::Impl
  {
    enum class Kind
    {
      umfpack,
      klu,
      amg
    } kind;
    double krylov_tolerance;
    unsigned krylov_iterations = 0;

    SparseDirectUMFPACK umfpack;

    // Trilinos objects touch MPI when constructed: made after ensure_mpi()
    struct Trilinos
    {
      TrilinosWrappers::SparseMatrix                  matrix;
      SolverControl                                   direct_control;
      std::unique_ptr<TrilinosWrappers::SolverDirect> klu;
      TrilinosWrappers::PreconditionAMG               amg;
      TrilinosWrappers::MPI::Vector                   x, b;
    };
    std::unique_ptr<Trilinos> trilinos;
  };

  void make_linear_system(const DoFHandler<2> &dof, const std::vector<bool> &fixed,
                          std::vector<types::global_dof_index> &fixed_dofs,
                          AffineConstraints<double> &constraints, SparsityPattern &pattern,
                          SparseMatrix<double> &matrix)
  {
    constraints.clear();
    fixed_dofs.clear();
    for (types::global_dof_index i = 0; i < dof.n_dofs(); ++i)
      if (fixed[i])
        {
          fixed_dofs.push_back(i);
          constraints.add_line(i);
        }
    constraints.close();
    DynamicSparsityPattern dsp(dof.n_dofs());
    DoFTools::make_sparsity_pattern(dof, dsp, constraints, false);
    pattern.copy_from(dsp);
    matrix.reinit(pattern);
  }

  LinearSolver::LinearSolver(const std::string &kind, const double krylov_tolerance)
    : impl(std::make_unique<Impl>())
  {
    if (kind == "UMFPACK")
      impl->kind = Impl::Kind::umfpack;
    else if (kind == "KLU")
      impl->kind = Impl::Kind::klu;
    else if (kind == "AMG")
      impl->kind = Impl::Kind::amg;
    else
      throw std::invalid_argument("FE/Linear solver: unknown '" + kind +
                                  "' (UMFPACK, KLU or AMG)");
    impl->krylov_tolerance = krylov_tolerance;
    if (impl->kind != Impl::Kind::umfpack)
      {
        ensure_mpi();
        impl->trilinos = std::make_unique<Impl::Trilinos>();
      }
  }

  LinearSolver::~LinearSolver() = default;

  void LinearSolver::factorise(const SparseMatrix<double> &A, const DoFHandler<2> &dof)
  {
    Impl &I = *impl;
    if (I.kind == Impl::Kind::umfpack)
      {
        I.umfpack.initialize(A);
        return;
      }
    auto &T = *I.trilinos;
    // a serial copy (the one process owns every row)
    T.matrix.reinit(A, 0.0, true, nullptr);
    const IndexSet all = complete_index_set(A.m());
    T.x.reinit(all, MPI_COMM_SELF);
    T.b.reinit(all, MPI_COMM_SELF);
    if (I.kind == Impl::Kind::klu)
      {
        T.klu = std::make_unique<TrilinosWrappers::SolverDirect>(
          T.direct_control, TrilinosWrappers::SolverDirect::AdditionalData(false, "Amesos_Klu"));
        T.klu->initialize(T.matrix);
      }
    else
      {
        // vector-valued elasticity: the rigid translations (one constant
        // mode per component) as near null space
        TrilinosWrappers::PreconditionAMG::AdditionalData data;
        data.elliptic              = true;
        data.higher_order_elements = true; // P2
        data.n_cycles              = 1;
        data.smoother_sweeps       = 2;
        data.aggregation_threshold = 0.02;
        DoFTools::extract_constant_modes(dof, ComponentMask(), data.constant_modes);
        T.amg.initialize(T.matrix, data);
      }
  }

  void LinearSolver::solve(Vector<double> &x, const Vector<double> &b)
  {
    Impl &I = *impl;
    if (I.kind == Impl::Kind::umfpack)
      {
        I.umfpack.vmult(x, b);
        return;
      }
    auto &T = *I.trilinos;
    for (unsigned i = 0; i < b.size(); ++i)
      T.b[i] = b[i];
    T.b.compress(VectorOperation::insert);
    T.x = 0;
    if (I.kind == Impl::Kind::klu)
      T.klu->solve(T.x, T.b);
    else
      {
        SolverControl control(std::max<unsigned>(1000, b.size() / 10),
                              I.krylov_tolerance * b.l2_norm());
        TrilinosWrappers::SolverGMRES gmres(
          control, TrilinosWrappers::SolverGMRES::AdditionalData(false, 200));
        try
          {
            gmres.solve(T.matrix, T.x, T.b, T.amg);
          }
        catch (const SolverControl::NoConvergence &)
          {
            throw;
          }
        catch (const std::exception &)
          {
            // AztecOO's own stops (e.g. "loss of precision") as a failed solve
            throw SolverControl::NoConvergence(control.last_step(), control.last_value());
          }
        I.krylov_iterations += control.last_step();
      }
    for (unsigned i = 0; i < x.size(); ++i)
      x[i] = T.x[i];
  }

  unsigned LinearSolver::krylov_iterations() const
  {
    return impl->krylov_iterations;
  }
} // namespace geompm
