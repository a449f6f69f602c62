#include <geompm/material/constitutive.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace geompm;

namespace
{
  MaterialSpec clay(double G = 167.8e3, double nu = 0.49, double su = 1e3)
  {
    MaterialSpec m;
    m.type           = MaterialType::von_mises;
    m.density        = 1600;
    m.shear_modulus  = G;
    m.poisson_ratio  = nu;
    m.shear_strength = su;
    return m;
  }
} // namespace

TEST(VonMises, ReturnLandsOnYieldSurface)
{
  const auto          m = clay();
  const VonMisesModel vm(m);
  // a large general strain increment from a stressed state
  double       s[4] = {-2e3, -1e3, 300, -1.5e3};
  const double L[4] = {0.02, 0.015, -0.004, -0.01};
  const double p0   = (s[0] + s[1] + s[3]) / 3.;
  // the trial state: the same step with a strength it cannot reach
  double trial[4] = {s[0], s[1], s[2], s[3]};
  EXPECT_EQ(vm.update(L, 1.0, trial, 1e30), 0.);
  const double dxi  = vm.update(L, 1.0, s, m.shear_strength);
  // J2 written out here (sxx, syy, sxy, szz; the out-of-plane deviator
  // counts), not through the code's sqrt_j2
  auto j2 = [](const double *t) {
    const double p = (t[0] + t[1] + t[3]) / 3.;
    return 0.5 * ((t[0] - p) * (t[0] - p) + (t[1] - p) * (t[1] - p) + (t[3] - p) * (t[3] - p)) +
           t[2] * t[2];
  };
  const double q_trial = std::sqrt(j2(trial));
  ASSERT_GT(q_trial, 2 * m.shear_strength) << "the step is to go well past yield";
  EXPECT_NEAR(std::sqrt(j2(s)), m.shear_strength, 1e-9 * m.shear_strength);
  // SPEC 4: dxi = (sqrt(J2_trial) - s_u) / G
  EXPECT_NEAR(dxi, (q_trial - m.shear_strength) / m.shear_modulus, 1e-12);
  // radial return: the deviator is the trial one scaled by s_u / q_trial,
  // the mean stress that of the trial state
  const double pt = (trial[0] + trial[1] + trial[3]) / 3., p = (s[0] + s[1] + s[3]) / 3.;
  const double r  = m.shear_strength / q_trial;
  EXPECT_NEAR(p, pt, 1e-9 * std::abs(pt));
  for (const int c : {0, 1, 3})
    EXPECT_NEAR(s[c] - p, r * (trial[c] - pt), 1e-9 * m.shear_strength) << "component " << c;
  EXPECT_NEAR(s[2], r * trial[2], 1e-9 * m.shear_strength);
  const double K = m.bulk_modulus();
  EXPECT_NEAR(p, p0 + K * (L[0] + L[3]), 1e-6 * K * 0.01);
}

TEST(VonMises, ElasticBelowYield)
{
  const auto          m = clay();
  const VonMisesModel vm(m);
  double              s[4] = {0, 0, 0, 0};
  const double        dg   = 1e-3 * m.shear_strength / m.shear_modulus; // tiny shear
  const double        L[4] = {0, dg, 0, 0};
  EXPECT_EQ(vm.update(L, 1.0, s, m.shear_strength), 0.);
  EXPECT_NEAR(s[2], m.shear_modulus * dg, 1e-12 * m.shear_strength);
}

TEST(VonMises, PlasticShearStrainInSimpleShear)
{
  // Simple shear v_x = gamma_dot y: after yield every increment dgamma
  // becomes plastic, xi = gamma - s_u/G (engineering shear strain).
  const auto          m = clay(100e3, 0.49, 1e3);
  const VonMisesModel vm(m);
  double              s[4] = {0, 0, 0, 0}, xi = 0;
  const double        gamma_dot = 1.0, dt = 1e-4;
  const double        L[4]      = {0, gamma_dot, 0, 0};
  const int           n         = 1000; // gamma = 0.1
  for (int k = 0; k < n; ++k)
    xi += vm.update(L, dt, s, m.shear_strength);
  const double gamma = n * gamma_dot * dt;
  // the Jaumann spin rotates the shear stress a little into normal
  // components; s_xy stays at the strength within O(gamma^2)
  EXPECT_NEAR(xi, gamma - m.shear_strength / m.shear_modulus, 2e-3 * gamma);
  EXPECT_NEAR(sqrt_j2(s), m.shear_strength, 1e-9 * m.shear_strength);
}

TEST(Elastic, JaumannRigidSpinRotatesStress)
{
  // Pure spin W (L = [[0, -w], [w, 0]]): the stress rotates with the body,
  // its invariants are unchanged to first order, no elastic increment.
  MaterialSpec m = clay();
  m.type         = MaterialType::elastic;
  const ElasticModel el(m);
  double             s[4] = {-3e3, -1e3, 0, -2e3};
  const double       w = 0.1, dt = 1e-3;
  const double       L[4] = {0, -w, w, 0};
  for (int k = 0; k < 1000; ++k) // rotate by 0.1 rad
    el.update(L, dt, s);
  const double th = 0.1, c = std::cos(th), sn = std::sin(th);
  // R s R^T with s = diag(-3e3, -1e3)
  EXPECT_NEAR(s[0], -3e3 * c * c - 1e3 * sn * sn, 1.0);
  EXPECT_NEAR(s[1], -3e3 * sn * sn - 1e3 * c * c, 1.0);
  EXPECT_NEAR(s[2], (-3e3 + 1e3) * c * sn, 1.0);
  EXPECT_NEAR(s[3], -2e3, 1e-9);
}

TEST(Elastic, EnergyDensityOfUniaxialStrain)
{
  MaterialSpec m;
  m.shear_modulus = 1e6;
  m.poisson_ratio = 0.25;
  const double lambda = m.bulk_modulus() - 2. / 3. * m.shear_modulus;
  const double e      = 1e-3; // uniaxial strain e_xx
  const double s[4]   = {(lambda + 2 * m.shear_modulus) * e, lambda * e, 0, lambda * e};
  EXPECT_NEAR(elastic_energy_density(s, m.bulk_modulus(), m.shear_modulus),
              0.5 * (lambda + 2 * m.shear_modulus) * e * e, 1e-9);
}
