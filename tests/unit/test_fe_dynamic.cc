// The dynamic FE run-out mode (SPEC 5, Newmark average acceleration on P2
// triangles, rigid seabed without separation, regularised maximum-shear
// interface): an elastic block on the rotated-gravity seabed of
// runout_rotated slides freely at g sin(beta) without friction, and stays
// (creeps at the regularisation's v_reg atanh(tau/tau_max)) when tau_max
// is above the driving shear.
#include <geompm/base/scene_reader.h>
#include <geompm/fe/dynamic_runout.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

using namespace geompm;

namespace
{
  const std::string prm = std::string(GEOMPM_SOURCE_DIR) + "/prm/runout_rotated.prm";

  /// A 4 m x 1 m elastic block on runout_rotated's seabed (gravity at 5
  /// degrees), geostatic with K0 = 0 (in equilibrium normal to the base,
  /// free end faces), 0.5 m elements, dt = 0.02 s, to t = 1 s.
  Scene block(const std::string &name, const std::vector<std::string> &extra)
  {
    const std::string dir = (std::filesystem::temp_directory_path() / ("geompm_fe_dynamic_" + name)).string();
    std::vector<std::string> o = {"Solver=FE",
                                  "Bodies/slide/Shape=rectangle",
                                  "Bodies/slide/Rectangle=0, 0, 4, 1",
                                  "Materials/clay/Type=elastic",
                                  "Loads/Geostatic/Surface level=1",
                                  "Loads/Geostatic/K0=0",
                                  "FE/Coarse element size=0.5",
                                  "FE/Dynamic time step=0.02",
                                  "Time/End time=1",
                                  "Time/Stop speed=0",
                                  "Output/Series interval=0.1",
                                  "Output/Progress interval=0",
                                  "Output/Directory=" + dir};
    o.insert(o.end(), extra.begin(), extra.end());
    return read_scene(prm, o);
  }
} // namespace

TEST(FeDynamic, RunoutSceneIsRecognised)
{
  EXPECT_TRUE(is_dynamic_runout_scene(read_scene(prm, {"Solver=FE"})));
  // no gravity: not a run-out
  EXPECT_FALSE(is_dynamic_runout_scene(read_scene(prm, {"Loads/Gravity=0, 0"})));
}

// Smooth base: a rigid-body translation at a = g sin(beta) = 0.855006 m/s^2,
// which the average-acceleration rule integrates exactly (constant a).
TEST(FeDynamic, FrictionlessBlockSlidesAtGSinBeta)
{
  DynamicRunoutSolver s(block("smooth", {"Contact/base/Tangential=smooth"}));
  EXPECT_EQ(s.run(), 0);
  const auto & r = s.result();
  const double g_sin = 0.855006, t = 1;
  EXPECT_NEAR(r.time, t, 1e-12);
  EXPECT_NEAR(r.mean_velocity_x, g_sin * t, 1e-4 * g_sin * t);
  EXPECT_NEAR(r.mean_displacement_x, 0.5 * g_sin * t * t, 1e-4 * 0.5 * g_sin * t * t);
  EXPECT_NEAR(r.runout, 0.5 * g_sin * t * t, 1e-3 * 0.5 * g_sin * t * t);
  // gravity work into kinetic energy, no interface dissipation
  EXPECT_LT(std::abs(r.energy_balance_error), 1e-4);
}

// tau_max = 2.5 kPa against a driving shear rho' g sin(beta) H = 523 Pa:
// the block stays. The regularised law lets it creep at v_reg
// atanh(523/2500) = 0.21 v_reg = 2.1e-4 m/s (v_reg = 1 mm/s here; with
// the default 1 cm/s, 2.1 mm/s); the start (no friction at
// v = 0) leaves an elastic shear vibration of the block (Newmark average
// acceleration does not damp it) of a few mm/s.
TEST(FeDynamic, BlockStaysWhenTauMaxExceedsTheDrivingShear)
{
  DynamicRunoutSolver s(block("stick", {"FE/Slip regularisation velocity=0.001"}));
  EXPECT_EQ(s.run(), 0);
  const auto & r = s.result();
  const double g_sin = 0.855006;
  EXPECT_LT(std::abs(r.mean_velocity_x), 0.01 * g_sin);       // free sliding: 0.855 m/s
  EXPECT_LT(std::abs(r.mean_displacement_x), 0.002);          // free sliding: 0.43 m
  EXPECT_LT(std::abs(r.energy_balance_error), 0.05);
}
