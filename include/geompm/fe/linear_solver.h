#pragma once
// The linear solver of the FE Newton steps (SPEC 5): deal.II's UMFPACK, or
// Trilinos (Amesos KLU direct, ML AMG-preconditioned GMRES) through
// deal.II's wrappers. Include it only from FE code (deal.II types).

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>

#include <memory>
#include <string>
#include <vector>

namespace geompm
{
  /// The Newton system of a mesh: homogeneous constraints on the dofs
  /// marked in @p fixed (listed in @p fixed_dofs), and the matrix on the
  /// sparsity of @p dof without the constrained couplings.
  void make_linear_system(const dealii::DoFHandler<2> &dof, const std::vector<bool> &fixed,
                          std::vector<dealii::types::global_dof_index> &fixed_dofs,
                          dealii::AffineConstraints<double> &           constraints,
                          dealii::SparsityPattern &                     pattern,
                          dealii::SparseMatrix<double> &                matrix);

  class LinearSolver
  {
  public:
    /// @p kind "UMFPACK", "KLU" or "AMG"; @p krylov_tolerance the GMRES
    /// residual relative to the right-hand side (AMG only). The Trilinos
    /// kinds initialise MPI (one process) if nobody has.
    LinearSolver(const std::string &kind, double krylov_tolerance);
    ~LinearSolver();

    /// Factorises @p A (direct) or copies it and builds the AMG hierarchy
    /// (near null space: the rigid translations of @p dof's two
    /// displacement components); solve() then uses this matrix until the
    /// next call (the modified Newton steps reuse it).
    void factorise(const dealii::SparseMatrix<double> &A, const dealii::DoFHandler<2> &dof);

    /// x = A^-1 b with the last factorised A. AMG: throws when GMRES does
    /// not reach the tolerance.
    void solve(dealii::Vector<double> &x, const dealii::Vector<double> &b);

    /// AMG: the GMRES iterations of all solves so far (0 for direct).
    unsigned krylov_iterations() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl;
  };
} // namespace geompm
