#include <geompm/mpm/shape_functions.h>

#include <gtest/gtest.h>

using namespace geompm;

// Values of the SPEC 1 table (uGIMP, h = 1) at chosen points.
TEST(GimpShape, MatchesSpecTable)
{
  const double lp = 0.25;
  // |xi| < lp: 1 - (xi^2 + lp^2) / (2 h lp)
  EXPECT_NEAR(GimpShape::value(0.1, lp), 1. - (0.01 + 0.0625) / 0.5, 1e-15);
  EXPECT_NEAR(GimpShape::derivative(0.1, lp), -0.1 / 0.25, 1e-15);
  // lp .. h - lp: 1 - |xi|/h
  EXPECT_NEAR(GimpShape::value(-0.5, lp), 0.5, 1e-15);
  EXPECT_NEAR(GimpShape::derivative(-0.5, lp), 1., 1e-15);
  // h - lp .. h + lp: (h + lp - |xi|)^2 / (4 h lp)
  EXPECT_NEAR(GimpShape::value(1.1, lp), 0.15 * 0.15 / 1., 1e-15);
  EXPECT_NEAR(GimpShape::derivative(1.1, lp), -0.15 / 0.5, 1e-15);
  // beyond h + lp: 0
  EXPECT_EQ(GimpShape::value(1.3, lp), 0.);
  EXPECT_EQ(GimpShape::derivative(-1.3, lp), 0.);
  // continuity at the break points
  for (double xi : {lp, 1. - lp, 1. + lp})
    EXPECT_NEAR(GimpShape::value(xi - 1e-12, lp), GimpShape::value(xi + 1e-12, lp), 1e-10);
}

TEST(GimpShape, PartitionOfUnityAndZeroGradientSum)
{
  for (double lp : {0.5 / 1, 0.5 / 2, 0.5 / 3, 0.5 / 4})
    for (double r = 0.013; r < 3.0; r += 0.0371)
      {
        double    S[3], dS[3];
        const int first = GimpShape::weights(r, std::min(lp, 0.49), S, dS);
        EXPECT_NEAR(S[0] + S[1] + S[2], 1., 1e-14) << "r = " << r;
        EXPECT_NEAR(dS[0] + dS[1] + dS[2], 0., 1e-13) << "r = " << r;
        // first moment: sum S_i x_i = x_p, sum dS_i x_i = 1 (linear
        // completeness: a linear field is carried exactly, with its gradient)
        double m1 = 0, g1 = 0;
        for (int k = 0; k < 3; ++k)
          {
            m1 += S[k] * (first + k);
            g1 += dS[k] * (first + k);
          }
        EXPECT_NEAR(m1, r, 1e-13) << "r = " << r << ", lp = " << lp;
        EXPECT_NEAR(g1, 1., 1e-13) << "r = " << r << ", lp = " << lp;
      }
}

TEST(GimpShape, BranchFreeWeightsEqualTheSpecTable)
{
  // weights() uses closed forms (no branches); they must equal the
  // piecewise table of value() and derivative() node by node
  for (double lp : {0.5, 0.25, 0.5 / 3, 0.125})
    for (double r = -1.987; r < 3.0; r += 0.00731)
      {
        double    S[3], dS[3];
        const int first = GimpShape::weights(r, lp, S, dS);
        for (int k = 0; k < 3; ++k)
          {
            EXPECT_NEAR(S[k], GimpShape::value(r - (first + k), lp), 1e-14)
              << "r = " << r << ", lp = " << lp << ", node " << k;
            EXPECT_NEAR(dS[k], GimpShape::derivative(r - (first + k), lp), 1e-13)
              << "r = " << r << ", lp = " << lp << ", node " << k;
          }
      }
}

TEST(GimpShape, StencilCoversSupport)
{
  // Every node outside the 3-node stencil has zero weight.
  const double lp = 0.25;
  for (double r = 0.0; r < 2.0; r += 0.01)
    {
      double    S[3], dS[3];
      const int first = GimpShape::weights(r, lp, S, dS);
      EXPECT_EQ(GimpShape::value(r - (first - 1), lp), 0.);
      EXPECT_EQ(GimpShape::value(r - (first + 3), lp), 0.);
    }
}

TEST(LinearShape, PartitionOfUnityAndReproducesPosition)
{
  for (double r = 0.05; r < 4.; r += 0.173)
    {
      double    S[2], dS[2];
      const int first = LinearShape::weights(r, 0, S, dS);
      EXPECT_NEAR(S[0] + S[1], 1., 1e-15);
      EXPECT_NEAR(S[0] * first + S[1] * (first + 1), r, 1e-14);
      EXPECT_NEAR(dS[0] + dS[1], 0., 1e-15);
    }
}

TEST(GimpShape, TwoDimensionalProductPartitionOfUnity)
{
  const double lp = 0.25;
  double       Sx[3], dSx[3], Sy[3], dSy[3];
  GimpShape::weights(3.37, lp, Sx, dSx);
  GimpShape::weights(1.81, lp, Sy, dSy);
  double s = 0, gx = 0, gy = 0;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i)
      {
        s += Sx[i] * Sy[j];
        gx += dSx[i] * Sy[j];
        gy += Sx[i] * dSy[j];
      }
  EXPECT_NEAR(s, 1., 1e-14);
  EXPECT_NEAR(gx, 0., 1e-14);
  EXPECT_NEAR(gy, 0., 1e-14);
}
