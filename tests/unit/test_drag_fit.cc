#include <geompm/analysis/drag_fit.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

using namespace geompm;

// The linear fit recovers N_p and C_d of exact data and ignores the runs
// below J_min (there q is strength-controlled and far from the line).
TEST(DragFit, LinearFitRecoversNpAndCdAboveJmin)
{
  const std::vector<double> J = {0.05, 1, 5, 10, 20, 30, 40};
  std::vector<double>       q;
  for (double j : J)
    q.push_back(j < 10 ? 7.0 : 4.5 + 0.5 * 0.85 * j);
  const auto f = fit_linear_drag(J, q, 10);
  EXPECT_EQ(f.n, 4u);
  EXPECT_NEAR(f.Np, 4.5, 1e-10);
  EXPECT_NEAR(f.Cd, 0.85, 1e-10);
  EXPECT_LT(f.rms, 1e-10);
  // all runs: the low-J points pull the line away
  const auto all = fit_linear_drag(J, q, 0);
  EXPECT_GT(std::abs(all.Np - 4.5), 0.5);
}

// The hyperbola q^2 = a + bJ + cJ^2 is recovered exactly, with its limits
// q(0) = sqrt(a) and the asymptote N_p,inf + C_d,inf J/2.
TEST(DragFit, HyperbolicFitRecoversItsLimits)
{
  const double        q0 = 7.1, Np = 3.0, half_cd = 0.45; // c = half_cd^2, b = 2 Np half_cd
  const double        a = q0 * q0, b = 2 * Np * half_cd, c = half_cd * half_cd;
  std::vector<double> J = {0.05, 0.5, 2, 5, 10, 20, 40}, q;
  for (double j : J)
    q.push_back(std::sqrt(a + b * j + c * j * j));
  const auto f = fit_hyperbolic_drag(J, q);
  EXPECT_NEAR(f.q0, q0, 1e-8);
  EXPECT_NEAR(f.Np_inf, Np, 1e-8);
  EXPECT_NEAR(f.Cd_inf, 2 * half_cd, 1e-8);
  EXPECT_NEAR(f(40.), q.back(), 1e-8);
  EXPECT_LT(f.rms, 1e-8);
}

// Too few runs, or a CSV without the named columns, is an error with a
// message, not a silent fit.
TEST(DragFit, BadInputIsRefused)
{
  EXPECT_THROW(fit_linear_drag({1, 20}, {5, 9}, 10), std::runtime_error);
  EXPECT_THROW(fit_hyperbolic_drag({1, 2}, {5, 6}), std::runtime_error);
  EXPECT_THROW(fit_linear_drag({10, 10, 10}, {5, 6, 7}, 10), std::runtime_error); // rank 1
  const std::string file = testing::TempDir() + "drag_fit_bad.csv";
  std::ofstream(file) << "velocity,force\n1,2\n";
  try
    {
      fit_drag_file(file, 10);
      FAIL() << "expected an error";
    }
  catch (const std::runtime_error &e)
    {
      EXPECT_NE(std::string(e.what()).find("no column 'J'"), std::string::npos) << e.what();
    }
  std::remove(file.c_str());
}

// q that levels off at large J (q^2 concave in J: c < 0) has no linear
// asymptote; the JSON says null there (JSON has no NaN) and stays readable
TEST(DragFit, FileFitWritesNullForAMissingAsymptote)
{
  const std::string file = testing::TempDir() + "drag_fit_concave.csv";
  {
    std::ofstream f(file);
    f << "J,q\n";
    for (double J : {0.5, 2., 5., 10., 20., 30.})
      f << J << "," << std::sqrt(50. + 16. * J - 0.05 * J * J) << "\n";
  }
  const std::string json = fit_drag_file(file, 0);
  std::remove(file.c_str());
  EXPECT_EQ(json.find("nan"), std::string::npos) << json;
  EXPECT_NE(json.find("\"Np_inf\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"Cd_inf\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"q0\": 7.071"), std::string::npos) << json; // sqrt(50), q written to 6 digits
}
