#pragma once
// von Mises return mapping with its consistent tangent for the FE solver
// (SPEC 5). Uses deal.II tensors: include it only from FE code and tests.

#include <deal.II/base/quadrature.h>
#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/vector.h>

#include <vector>

#include <cmath>

namespace geompm
{
  /// The 3-point rule of the 6-node triangle (RITSS, Abaqus CPE6): points
  /// (1/6, 1/6), (2/3, 1/6), (1/6, 2/3), weight 1/6 each; exact for
  /// quadratics, so for the stiffness of a straight-sided P2 element.
  /// (deal.II's QGaussSimplex<2>(2) has 4 points.)
  inline dealii::Quadrature<2> three_point_rule()
  {
    using dealii::Point;
    return dealii::Quadrature<2>({Point<2>(1. / 6, 1. / 6), Point<2>(2. / 3, 1. / 6),
                                  Point<2>(1. / 6, 2. / 3)},
                                 {1. / 6, 1. / 6, 1. / 6});
  }

  /// 3D (plane strain) small strain of a 2D symmetric gradient.
  inline dealii::SymmetricTensor<2, 3> embed(const dealii::SymmetricTensor<2, 2> &e)
  {
    dealii::SymmetricTensor<2, 3> E;
    E[0][0] = e[0][0];
    E[1][1] = e[1][1];
    E[0][1] = e[0][1];
    return E;
  }

  /// Adds Gauss point q's internal force B^T sigma JxW to @p cell_force
  /// and, with @p with_matrix, its tangent B^T D B JxW to @p cell_matrix
  /// (plane strain; @p B is scratch space of the cell's dofs).
  inline void add_gauss_point(const dealii::FEValues<2> &fev, const unsigned q,
                              const dealii::SymmetricTensor<2, 3> &sigma,
                              const dealii::SymmetricTensor<4, 3> &D, const bool with_matrix,
                              std::vector<dealii::SymmetricTensor<2, 3>> &B,
                              dealii::Vector<double> &cell_force,
                              dealii::FullMatrix<double> &cell_matrix)
  {
    const dealii::FEValuesExtractors::Vector disp(0);
    const unsigned                           nd  = B.size();
    const double                             JxW = fev.JxW(q);
    for (unsigned i = 0; i < nd; ++i)
      B[i] = embed(fev[disp].symmetric_gradient(i, q));
    for (unsigned i = 0; i < nd; ++i)
      {
        cell_force(i) += (sigma * B[i]) * JxW;
        if (with_matrix)
          {
            // K_ij = B_i : D : B_j (the order matters for a D without
            // major symmetry; the radial return's D has it)
            const dealii::SymmetricTensor<2, 3> BD = B[i] * D;
            for (unsigned j = 0; j < nd; ++j)
              cell_matrix(i, j) += (BD * B[j]) * JxW;
          }
      }
  }

  /// von Mises (sqrt J2 <= s_u) radial return of the trial stress, in
  /// place, and its consistent tangent (de Souza Neto, Peric & Owen 2008,
  /// box 7.3 with H = 0): D = K 1x1 + 2G theta (I_dev - N x N) with
  /// theta = s_u / sqrt(J2_trial) and N the unit trial deviator; the
  /// elastic D = K 1x1 + 2G I_dev below yield; @p theta_floor > 0 bounds
  /// theta in the tangent from below. Returns true when plastic.
  inline bool von_mises_return(dealii::SymmetricTensor<2, 3> &stress,
                               dealii::SymmetricTensor<4, 3> &tangent, const double K,
                               const double G, const double su,
                               const double theta_floor = 0)
  {
    using namespace dealii;
    static const SymmetricTensor<2, 3> I     = unit_symmetric_tensor<3>();
    static const SymmetricTensor<4, 3> I_dev = deviator_tensor<3>();
    static const SymmetricTensor<4, 3> IxI   = outer_product(I, I);
    const SymmetricTensor<2, 3>        s     = deviator(stress);
    const double                       norm  = s.norm(); // sqrt(s:s) = sqrt(2 J2)
    const double                       q     = norm / std::sqrt(2.);
    if (q <= su)
      {
        tangent = K * IxI + 2 * G * I_dev;
        return false;
      }
    const double theta = su / q;
    stress             = trace(stress) / 3. * I + theta * s;
    const auto N       = s / norm;
    // far beyond the surface (a Newton iterate that overshoots, or a
    // strength that dropped by softening) theta -> 0 leaves the deviatoric
    // stiffness near zero and the next Newton step huge; a floor on theta
    // in the tangent only (not in the stress) keeps the converged solution
    // and lets Newton recover, at the cost of its quadratic convergence
    const double theta_tangent = std::max(theta, theta_floor);
    tangent = K * IxI + 2 * G * theta_tangent * (I_dev - outer_product(N, N));
    return true;
  }

  /// One Gauss point's stress over an increment on the current
  /// configuration (the RITSS and dynamic solvers): the converged stress
  /// (sxx, syy, szz, sxy) rotated by the increment's spin (Jaumann, W_xy =
  /// (du_x/dy - du_y/dx)/2), plus the elastic trial of the strain
  /// increment sym(grad du) with K and G, returned to s_u
  /// (von_mises_return, @p theta_floor). Gives the stress, the tangent,
  /// the plane-strain increment (e_xx, e_yy, e_xy), sqrt(J2) of the trial
  /// stress, whether it was plastic and SPEC 4's dxi = (that - s_u) / G.
  struct GaussPointIncrement
  {
    dealii::SymmetricTensor<2, 3> stress;
    dealii::SymmetricTensor<4, 3> tangent;
    dealii::SymmetricTensor<2, 2> strain;
    double                        q_trial = 0;
    bool                          plastic = false;
    double                        dxi     = 0; ///< SPEC 4's (q_trial - s_u) / G when plastic
  };

  inline GaussPointIncrement von_mises_increment(const dealii::Tensor<2, 2> &grad,
                                                 const double sxx, const double syy,
                                                 const double szz, const double sxy,
                                                 const double K, const double G,
                                                 const double su,
                                                 const double theta_floor = 0)
  {
    using namespace dealii;
    GaussPointIncrement r;
    auto &              sigma = r.stress;
    sigma[0][0]               = sxx;
    sigma[1][1]               = syy;
    sigma[2][2]               = szz;
    sigma[0][1]               = sxy;
    const double w            = 0.5 * (grad[0][1] - grad[1][0]); // W_xy
    const double rx = 2 * w * sxy, ry = w * (syy - sxx);
    sigma[0][0] += rx;
    sigma[1][1] -= rx;
    sigma[0][1] += ry;
    r.strain[0][0]                 = grad[0][0];
    r.strain[1][1]                 = grad[1][1];
    r.strain[0][1]                 = 0.5 * (grad[0][1] + grad[1][0]);
    const SymmetricTensor<2, 3> de = embed(r.strain);
    sigma += K * trace(de) * unit_symmetric_tensor<3>() + 2 * G * deviator(de);
    r.q_trial = deviator(sigma).norm() / std::sqrt(2.);
    r.plastic = von_mises_return(sigma, r.tangent, K, G, su, theta_floor);
    if (r.plastic)
      r.dxi = (r.q_trial - su) / G;
    return r;
  }
} // namespace geompm
