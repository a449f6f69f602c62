#include <geompm/base/scene_reader.h>
#include <geompm/mpm/mpm_solver.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <string>

using namespace geompm;

namespace
{
  Scene block_scene(double E = 1e6, double rho = 1000, double vx = 0)
  {
    Scene s;
    s.name             = "unit";
    s.grid.origin      = {{0, 0}};
    s.grid.n_cells     = {{10, 6}};
    s.grid.cell_size   = 0.1;
    s.grid.boundary    = {{BoundaryType::free, BoundaryType::free, BoundaryType::free,
                           BoundaryType::free}};
    s.time.end_time    = 1;
    s.time.cfl         = 0.4;
    s.mpm.threads      = 1;
    MaterialSpec m;
    m.name          = "steel";
    m.density       = rho;
    m.poisson_ratio = 0.25;
    m.shear_modulus = E / 2.5;
    s.materials     = {m};
    BodySpec b;
    b.name             = "block";
    b.material         = "steel";
    b.shape            = "rectangle";
    b.outline          = {{{0.3, 0.2}}, {{0.7, 0.2}}, {{0.7, 0.4}}, {{0.3, 0.4}}};
    b.initial_velocity = {{std::to_string(vx), "0"}};
    s.bodies           = {b};
    s.output.progress_interval = 0;
    return s;
  }
} // namespace

TEST(Solver, CflTimeStep)
{
  const Scene s = block_scene(1e6, 1000, 3.0);
  MpmSolver   solver(s);
  solver.initialise();
  const auto & m = s.materials[0];
  const double c = std::sqrt(m.p_wave_modulus() / m.density);
  EXPECT_NEAR(solver.stable_time_step(), 0.4 * 0.1 / (c + 3.0), 1e-15);
}

TEST(Solver, SeedingMassAndPoints)
{
  const Scene s = block_scene();
  MpmSolver   solver(s);
  solver.initialise();
  // 4 x 2 cells of 2 x 2 points
  EXPECT_EQ(solver.points().size(), 32u);
  double m = 0;
  for (double pm : solver.points().mass)
    m += pm;
  EXPECT_NEAR(m, 1000 * 0.4 * 0.2, 1e-9);
}

TEST(Solver, SortOrdersPointsByCellAndKeepsTheirData)
{
  Scene     s = block_scene();
  MpmSolver solver(s);
  solver.initialise();
  auto &P = solver.points();
  // scramble: reverse the order and tag each point by its position
  std::vector<std::uint32_t> rev(P.size());
  for (std::size_t i = 0; i < P.size(); ++i)
    rev[i] = static_cast<std::uint32_t>(P.size() - 1 - i);
  std::vector<double> scratch;
  P.permute(rev, scratch);
  for (std::size_t i = 0; i < P.size(); ++i)
    P.sxx[i] = 1000 * P.x[i] + P.y[i];
  solver.sort_points();
  for (std::size_t i = 1; i < P.size(); ++i)
    EXPECT_LE(P.cell[i - 1], P.cell[i]);
  for (std::size_t i = 0; i < P.size(); ++i)
    {
      EXPECT_DOUBLE_EQ(P.sxx[i], 1000 * P.x[i] + P.y[i]);
      const unsigned cx = static_cast<unsigned>(std::floor(P.x[i] / 0.1));
      const unsigned cy = static_cast<unsigned>(std::floor(P.y[i] / 0.1));
      EXPECT_EQ(P.cell[i], cy * 10 + cx);
    }
}

TEST(Solver, FreeFlightConservesMomentumAndTranslates)
{
  // A stress-free block moving at constant velocity: one USL step moves it
  // by v dt exactly and keeps the momentum to round-off (GIMP partition of
  // unity), with both one and two threads.
  for (unsigned threads : {1u, 2u})
    {
      Scene s       = block_scene(1e6, 1000, 2.0);
      s.mpm.threads = threads;
      MpmSolver solver(s);
      solver.initialise();
      double x0 = 0;
      for (std::size_t i = 0; i < solver.points().size(); ++i)
        if (solver.points().id[i] == 0)
          x0 = solver.points().x[i];
      const double dt = solver.advance();
      const auto   t  = solver.totals();
      EXPECT_NEAR(t.momentum_x, 2.0 * t.mass, 1e-12 * t.mass);
      EXPECT_NEAR(t.momentum_y, 0.0, 1e-12 * t.mass);
      // point 0 may have moved in the sort; find by id
      const auto &P     = solver.points();
      bool        found = false;
      for (std::size_t i = 0; i < P.size(); ++i)
        if (P.id[i] == 0)
          {
            found = true;
            EXPECT_NEAR(P.x[i], x0 + 2.0 * dt, 1e-14);
          }
      EXPECT_TRUE(found) << "point 0 is to be in the store";
    }
}

namespace
{
  /// The message of the Instability that the next step of @p solver must
  /// throw (a test failure and "" if it does not).
  std::string instability_of_next_step(MpmSolver &solver)
  {
    try
      {
        solver.advance();
      }
    catch (const Instability &e)
      {
        return e.what();
      }
    ADD_FAILURE() << "expected an Instability";
    return "";
  }
} // namespace

TEST(Solver, NonFiniteStateStopsWithStepPointAndQuantity)
{
  Scene     s = block_scene();
  MpmSolver solver(s);
  solver.initialise();
  solver.points().sxx[3] = std::nan("");
  const std::string msg = instability_of_next_step(solver);
  EXPECT_NE(msg.find("step 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("point "), std::string::npos) << msg;
  EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
  EXPECT_NE(msg.find("block"), std::string::npos) << msg;
}

TEST(Solver, SpeedAboveMaximumSpeedStopsWithStepAndPoint)
{
  // The stability guard: a block in free flight at 2 m/s runs under a
  // limit of 2.5 m/s and stops at its first step under 1.5 m/s, naming the
  // step, the body and the speed.
  Scene s             = block_scene(1e6, 1000, 2.0);
  s.mpm.maximum_speed = 2.5;
  MpmSolver below(s);
  below.initialise();
  EXPECT_NO_THROW(below.advance());
  s.mpm.maximum_speed = 1.5;
  MpmSolver above(s);
  above.initialise();
  const std::string msg = instability_of_next_step(above);
  EXPECT_NE(msg.find("step 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("of body 'block'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("2 m/s, exceeds MPM/Maximum speed = 1.5"), std::string::npos) << msg;
}

namespace
{
  using Velocities = std::vector<std::array<double, 2>>;

  /// A stress-free 1.6 m x 1.6 m block (16 x 16 cells, 2 x 2 points per
  /// cell) on a 20 x 20 grid, free walls, no gravity.
  Scene large_block_scene()
  {
    Scene s             = block_scene(1e6, 1000, 0);
    s.grid.n_cells      = {{20, 20}};
    s.bodies[0].outline = {{{0.2, 0.2}}, {{1.8, 0.2}}, {{1.8, 1.8}}, {{0.2, 1.8}}};
    return s;
  }

  /// The point velocities of large_block_scene() after one step of 1e-9 s
  /// (the forces do nothing in it) with FLIP fraction 0 and the given XPIC
  /// order, started from the velocities @p v of all its points.
  Velocities velocity_update(unsigned xpic_order, const Velocities &v, unsigned threads = 1)
  {
    Scene s                 = large_block_scene();
    s.mpm.flip_fraction     = 0;
    s.mpm.xpic_order        = xpic_order;
    s.mpm.threads           = threads;
    s.time.fixed_time_step  = 1e-9;
    MpmSolver solver(s);
    solver.initialise();
    auto &P = solver.points();
    EXPECT_EQ(P.size(), v.size());
    for (std::size_t p = 0; p < P.size(); ++p)
      {
        P.vx[p] = v[p][0];
        P.vy[p] = v[p][1];
      }
    solver.advance();
    Velocities out(P.size());
    for (std::size_t p = 0; p < P.size(); ++p)
      out[p] = {{P.vx[p], P.vy[p]}};
    return out;
  }

  /// f(x, y) at the points of large_block_scene() (in the order
  /// initialise() leaves them).
  template <class F>
  Velocities velocity_field(F &&f)
  {
    MpmSolver solver(large_block_scene());
    solver.initialise();
    const auto &P = solver.points();
    Velocities  v(P.size());
    for (std::size_t p = 0; p < P.size(); ++p)
      v[p] = f(P.x[p], P.y[p]);
    return v;
  }
} // namespace

TEST(Solver, XpicIsTheTruncatedSeriesOfPicRoundTrips)
{
  // With A the PIC update (one points -> grid -> points round trip), XPIC(m)
  // must give [I - (I - A)^m] V (Hammerquist & Nairn 2017): 2AV - A^2 V for
  // m = 2 and 3AV - 3A^2 V + A^3 V for m = 3, at every point of the block
  // (its edges included), here with two threads. A is applied by PIC runs.
  const Velocities V = velocity_field([](double x, double y) {
    const double checker = (int(std::floor(4 * x)) + int(std::floor(4 * y))) % 2 ? 0.3 : -0.3;
    return std::array<double, 2>{{std::sin(7.1 * x) * std::cos(5.3 * y) + checker,
                                  std::cos(4.7 * x + 3.9 * y)}};
  });
  const Velocities AV = velocity_update(1, V), A2V = velocity_update(1, AV),
                   A3V = velocity_update(1, A2V);
  const Velocities X2 = velocity_update(2, V, 2), X3 = velocity_update(3, V, 2);
  double worst2 = 0, worst3 = 0, moved = 0;
  for (std::size_t p = 0; p < V.size(); ++p)
    for (unsigned d = 0; d < 2; ++d)
      {
        worst2 = std::max(worst2, std::abs(X2[p][d] - (2 * AV[p][d] - A2V[p][d])));
        worst3 = std::max(worst3,
                          std::abs(X3[p][d] - (3 * AV[p][d] - 3 * A2V[p][d] + A3V[p][d])));
        moved = std::max(moved, std::abs(X2[p][d] - AV[p][d]));
      }
  EXPECT_LT(worst2, 1e-7);
  EXPECT_LT(worst3, 1e-7);
  EXPECT_GT(moved, 1e-2); // XPIC(2) is not PIC on this field
}

TEST(Solver, XpicRemovesGridInvisibleNoiseAndKeepsResolvedMotion)
{
  // The interior points (4 cells and more from the block's edges) of
  // (a) a checkerboard of +-1 m/s over each cell's 2 x 2 points, which the
  //     grid does not see: PIC and XPIC(2) remove it;
  // (b) a shear wave v_x = sin(2 pi y / 8h): PIC keeps the factor lambda of
  //     its amplitude, XPIC(2) 1 - (1 - lambda)^2, nearer 1.
  auto interior = [](double x, double y) { return x > 0.6 && x < 1.4 && y > 0.6 && y < 1.4; };
  const Velocities checker = velocity_field([](double x, double y) {
    const double fx = 10 * x - std::floor(10 * x), fy = 10 * y - std::floor(10 * y);
    return std::array<double, 2>{{(fx < 0.5) == (fy < 0.5) ? 1. : -1., 0.}};
  });
  const Velocities wave = velocity_field([](double, double y) {
    return std::array<double, 2>{{std::sin(2 * M_PI * y / 0.8), 0.}};
  });
  const Velocities position = velocity_field([](double x, double y) {
    return std::array<double, 2>{{x, y}};
  });
  const Velocities pic_checker = velocity_update(1, checker), xpic_checker = velocity_update(2, checker);
  const Velocities pic_wave = velocity_update(1, wave), xpic_wave = velocity_update(2, wave);
  double largest_pic = 0, largest_xpic = 0, vv = 0, v_pic = 0, v_xpic = 0;
  for (std::size_t p = 0; p < checker.size(); ++p)
    if (interior(position[p][0], position[p][1]))
      {
        largest_pic  = std::max(largest_pic, std::hypot(pic_checker[p][0], pic_checker[p][1]));
        largest_xpic = std::max(largest_xpic, std::hypot(xpic_checker[p][0], xpic_checker[p][1]));
        vv += wave[p][0] * wave[p][0];
        v_pic += wave[p][0] * pic_wave[p][0];
        v_xpic += wave[p][0] * xpic_wave[p][0];
      }
  EXPECT_LT(largest_pic, 1e-8);
  EXPECT_LT(largest_xpic, 1e-8);
  const double lambda = v_pic / vv, kept = v_xpic / vv;
  EXPECT_GT(lambda, 0.5);
  EXPECT_LT(lambda, 0.98); // the wave is resolved, but PIC damps it
  EXPECT_NEAR(kept, 1 - (1 - lambda) * (1 - lambda), 0.01 * (1 - lambda));
}

namespace
{
  /// A weightless elastic column on a 0.4 m x 1.2 m grid, slip sides,
  /// fixed base, 10 kPa on the top face of body 0; PIC (FLIP fraction 0)
  /// damps the loading wave. The caller sets the bodies' outlines.
  Scene surcharged_column()
  {
    Scene s              = block_scene(1e6, 1000, 0);
    s.grid.n_cells       = {{4, 12}};
    s.grid.boundary      = {{BoundaryType::slip, BoundaryType::slip, BoundaryType::fixed,
                             BoundaryType::free}};
    s.surcharge.body     = 0;
    s.surcharge.face     = Face::top;
    s.surcharge.pressure = 1e4;
    s.mpm.flip_fraction  = 0;
    s.time.end_time      = 100;
    return s;
  }
} // namespace

TEST(Solver, SurchargeLoadsTheBodyFace)
{
  // Weightless elastic block, slip sides, fixed base, 10 kPa on its top
  // face; PIC (FLIP fraction 0) damps the loading wave. At rest the
  // vertical stress is the surcharge everywhere below the loaded row.
  // The same with the consistent form (nodal forces of the pressure on the
  // points' domains), whose work is taken at the nodes: the work equals the
  // elastic energy stored (+ what PIC damped), within the energy balance.
  for (const bool consistent : {false, true})
    {
      Scene s = surcharged_column();
      s.bodies[0].outline  = {{{0, 0}}, {{0.4, 0}}, {{0.4, 1.0}}, {{0, 1.0}}};
      s.surcharge.consistent = consistent;
      MpmSolver solver(s);
      solver.initialise();
      for (int k = 0; k < 3000; ++k)
        solver.advance();
      const auto &P = solver.points();
      double      mean = 0;
      unsigned    n    = 0;
      for (std::size_t i = 0; i < P.size(); ++i)
        if (P.y[i] < 0.8)
          {
            mean += P.syy[i];
            ++n;
          }
      mean /= n;
      EXPECT_NEAR(mean, -1e4, 0.005e4) << "consistent " << consistent;
      // work done by the surcharge is positive (it pushes the surface down)
      EXPECT_GT(solver.totals().external_work, 0.);
      EXPECT_LT(std::abs(solver.totals().balance_error), 0.02)
        << "consistent " << consistent;
    }
}

// MPM/Loaded points FLIP fraction: a PIC share on the points that carry the
// surcharge damps velocity noise there, which pure FLIP keeps (theory 8,
// 9.4). Alternating horizontal velocities of +-0.1 m/s on every point of
// the column (2 x 2 per cell), 20 steps: the loaded row's rms vx falls below
// 2 % of its start with loaded PIC and stays above half under FLIP, and the
// rows below are the same either way.
TEST(Solver, LoadedPointsFlipFractionDampsTheLoadedRowOnly)
{
  std::map<double, std::pair<double, double>> rms; // loaded FLIP -> (loaded, others)
  for (const double loaded_flip : {-1., 0.})
    {
      Scene s = surcharged_column();
      s.bodies[0].outline             = {{{0, 0}}, {{0.4, 0}}, {{0.4, 1.0}}, {{0, 1.0}}};
      s.bodies[0].points_per_cell     = 2;
      s.mpm.flip_fraction             = 1;
      s.mpm.loaded_flip_fraction      = loaded_flip;
      MpmSolver solver(s);
      solver.initialise();
      auto &P = solver.points();
      for (std::size_t p = 0; p < P.size(); ++p)
        P.vx[p] = (int(std::floor(P.x[p] / 0.05)) + int(std::floor(P.y[p] / 0.05))) % 2 ? 0.1 : -0.1;
      for (int k = 0; k < 20; ++k)
        solver.advance();
      double   sum[2] = {0, 0};
      unsigned n[2]   = {0, 0};
      for (std::size_t p = 0; p < P.size(); ++p)
        {
          const int loaded = P.fy[p] != 0;
          sum[loaded] += P.vx[p] * P.vx[p];
          ++n[loaded];
        }
      ASSERT_EQ(n[1], 8u); // the top row: 4 cells x 2 points
      rms[loaded_flip] = {std::sqrt(sum[1] / n[1]), std::sqrt(sum[0] / n[0])};
    }
  EXPECT_GT(rms[-1.].first, 0.05);  // FLIP keeps the loaded row's noise
  EXPECT_LT(rms[0.].first, 0.002);  // PIC there removes it
  EXPECT_GT(rms[0.].second, 0.05);  // the rows below keep FLIP
  EXPECT_NEAR(rms[0.].second, rms[-1.].second, 0.1 * rms[-1.].second);
}

// Follower surcharge (Loads/Surcharge/Follower, theory 7): on a top face
// tilted by 10 degrees the loaded points carry p times their share of the
// current surface along its inward normal, so the horizontal resultant is
// p B tan(theta) for a width B; the dead load keeps every force vertical,
// which amounts to a shear traction along the tilted face. Flat, the two
// are the same force.
TEST(Solver, FollowerSurchargeActsNormalToTheCurrentSurface)
{
  const double theta = 10 * M_PI / 180, p = 1e4, B = 0.4;
  for (const bool follower : {false, true})
    for (const bool tilted : {false, true})
      {
        Scene s = surcharged_column();
        s.bodies[0].outline     = {{{0, 0}}, {{B, 0}}, {{B, 0.8}}, {{0, 0.8}}};
        s.bodies[0].points_per_cell = 2;
        s.surcharge.follower    = follower;
        MpmSolver solver(s);
        solver.initialise();
        auto &P = solver.points();
        if (tilted) // a rigid shear of the geometry, no stress: y += x tan(theta)
          for (std::size_t i = 0; i < P.size(); ++i)
            P.y[i] += P.x[i] * std::tan(theta);
        solver.advance(); // the follower forces are set at the start of a step
        double   fx = 0, fy = 0, worst_angle = 0;
        unsigned loaded = 0;
        for (std::size_t i = 0; i < P.size(); ++i)
          if (P.fx[i] != 0 || P.fy[i] != 0)
            {
              fx += P.fx[i];
              fy += P.fy[i];
              ++loaded;
              // angle between the force and the inward normal (sin, -cos)
              const double nx = tilted ? std::sin(theta) : 0., ny = tilted ? -std::cos(theta) : -1.;
              worst_angle = std::max(worst_angle, std::abs(std::atan2(P.fx[i] * ny - P.fy[i] * nx,
                                                                      P.fx[i] * nx + P.fy[i] * ny)));
            }
        ASSERT_EQ(loaded, 8u) << "follower " << follower << " tilted " << tilted;
        EXPECT_NEAR(fy, -p * B, 1e-9 * p * B);
        if (follower && tilted)
          {
            EXPECT_NEAR(fx, p * B * std::tan(theta), 1e-9 * p * B);
            EXPECT_LT(worst_angle, 1e-9);
          }
        else
          {
            EXPECT_NEAR(fx, 0., 1e-9 * p * B);
          }
        if (!follower && tilted)
          {
            EXPECT_NEAR(worst_angle, theta, 1e-9); // vertical on a tilted face
          }
      }
}

// Consistent surcharge (Loads/Surcharge/Form = consistent, theory 7): a
// weightless block whose top falls at 27 degrees to a flat part (and one
// with a vertical step of 10 cells), at the stress -p the surcharge gives it, von Mises with s_u = 0.06 p (the
// remoulded clay of the softening T-bar). The nodal forces -p sum V grad S
// of the pressure on the points' domains balance that stress node by node:
// after 500 steps no point has moved and none carries a deviatoric stress.
// As point forces on the loaded row, the same load leaves the points at the
// slope (the step) at yield (a spurious deviatoric stress of order 0.1 p).
TEST(Solver, ConsistentSurchargeHoldsAnInclinedSurfaceAtRest)
{
  const double p = 9600;
  // the 27-degree top, and a vertical step of 10 cells (its face is loaded
  // over its whole height, not only near the loaded points at its ends)
  const std::vector<std::vector<std::array<double, 2>>> tops = {
    {{{0, 0}}, {{0.04, 0}}, {{0.04, 0.03}}, {{0.02, 0.03}}, {{0, 0.0402}}},
    {{{0, 0}}, {{0.04, 0}}, {{0.04, 0.03}}, {{0.02, 0.03}}, {{0.02, 0.05}}, {{0, 0.05}}}};
  for (const auto &outline : tops)
  {
  std::map<bool, std::pair<double, double>> worst; // consistent -> (sqrt J2, displacement)
  for (const bool consistent : {false, true})
    {
      Scene s                  = surcharged_column();
      s.grid.n_cells           = {{20, 30}};
      s.grid.cell_size         = 0.002;
      s.materials[0].type      = MaterialType::von_mises;
      s.materials[0].density   = 611.6;
      s.materials[0].shear_modulus = 335600;
      s.materials[0].poisson_ratio = 0.49;
      s.materials[0].shear_strength = 0.0625 * p;
      s.mpm.flip_fraction      = 1;
      s.mpm.density_scaling    = 1000;
      s.mpm.volumetric_averaging = VolumetricAveraging::cell;
      s.bodies[0].shape        = "polygon";
      s.bodies[0].outline      = outline;
      s.bodies[0].points_per_cell = 2;
      s.bodies[0].initial_stress  = {{-p, -p, 0, -p}};
      s.surcharge.pressure     = p;
      s.surcharge.follower     = true;
      s.surcharge.consistent   = consistent;
      MpmSolver solver(s);
      solver.initialise();
      for (int k = 0; k < 500; ++k)
        solver.advance();
      const auto &P = solver.points();
      double      j2 = 0, u = 0;
      for (std::size_t i = 0; i < P.size(); ++i)
        {
          const double m = (P.sxx[i] + P.syy[i] + P.szz[i]) / 3, dx = P.sxx[i] - m,
                       dy = P.syy[i] - m, dz = P.szz[i] - m;
          j2 = std::max(j2, std::sqrt(0.5 * (dx * dx + dy * dy + dz * dz) + P.sxy[i] * P.sxy[i]));
          u  = std::max(u, std::hypot(P.x[i] - P.x0[i], P.y[i] - P.y0[i]));
        }
      worst[consistent] = {j2, u};
    }
  EXPECT_LT(worst[true].first, 1e-9 * p);
  EXPECT_LT(worst[true].second, 1e-12);
  EXPECT_GT(worst[false].first, 0.05 * p); // point forces: at yield (s_u = 0.0625 p)
  EXPECT_GT(worst[false].second, 1e-5);    // and moving
  }
}

// Graded seeding (theory 9.4): a column split into two bodies of the same
// material, 2 x 2 points per cell above and 1 per cell below, is one
// continuum: the surcharge on the upper body reaches the lower body's
// points unchanged (were the bodies separate fields, the lower one would
// carry nothing), and the masses are those of the two areas.
TEST(Solver, BodiesOfOneMaterialWithDifferentPointsPerCellAreOneContinuum)
{
  Scene    s     = surcharged_column();
  BodySpec upper = s.bodies[0], lower = s.bodies[0];
  upper.name        = "upper";
  upper.outline     = {{{0, 0.5}}, {{0.4, 0.5}}, {{0.4, 1.0}}, {{0, 1.0}}};
  upper.points_per_cell = 2;
  lower.name        = "lower";
  lower.outline     = {{{0, 0}}, {{0.4, 0}}, {{0.4, 0.5}}, {{0, 0.5}}};
  lower.points_per_cell = 1;
  s.bodies          = {upper, lower}; // the surcharge stays on body 0
  MpmSolver solver(s);
  solver.initialise();
  const auto &P = solver.points();
  // 4 x 5 cells of 2 x 2 points above, 4 x 5 cells of 1 point below
  ASSERT_EQ(P.size(), 80u + 20u);
  double mass[2] = {0, 0};
  for (std::size_t i = 0; i < P.size(); ++i)
    mass[P.body[i]] += P.mass[i];
  EXPECT_NEAR(mass[0], 1000 * 0.4 * 0.5, 1e-9);
  EXPECT_NEAR(mass[1], 1000 * 0.4 * 0.5, 1e-9);
  for (int k = 0; k < 3000; ++k)
    solver.advance();
  double   mean[2] = {0, 0};
  unsigned n[2]    = {0, 0};
  for (std::size_t i = 0; i < P.size(); ++i)
    if (P.y[i] < 0.8)
      {
        mean[P.body[i]] += P.syy[i];
        ++n[P.body[i]];
      }
  ASSERT_GT(n[0], 0u);
  ASSERT_EQ(n[1], 20u);
  EXPECT_NEAR(mean[0] / n[0], -1e4, 0.005e4);
  EXPECT_NEAR(mean[1] / n[1], -1e4, 0.005e4);
}

// G(z) = G s_u0(z)/s_um: the time step follows the stiffest (deepest) point.
TEST(Solver, ModulusFollowingStrengthSetsTheTimeStep)
{
  Scene s                 = block_scene(1e6, 1000, 0.0);
  auto &m                 = s.materials[0];
  m.type                  = MaterialType::von_mises;
  m.shear_strength        = 1000;
  m.strength.gradient     = 20000; // Pa/m
  m.strength.datum        = 0.4;   // the block's top
  m.modulus_follows_strength = true;
  MpmSolver solver(s);
  solver.initialise();
  // deepest point centre: y0 = 0.2 + h/4 = 0.225, z = 0.175
  const double f = (1000 + 20000 * 0.175) / 1000;
  const double c = std::sqrt(f * m.p_wave_modulus() / m.density);
  EXPECT_NEAR(solver.stable_time_step(), 0.4 * 0.1 / c, 1e-15);
  m.modulus_follows_strength = false;
  MpmSolver uniform(s);
  uniform.initialise();
  EXPECT_NEAR(uniform.stable_time_step(), 0.4 * 0.1 / std::sqrt(m.p_wave_modulus() / m.density),
              1e-15);
}

// Geostatic stress below an inclined surface (a soil layer on a physical
// slope): sigma_n = -gamma' d with d the depth normal to the surface,
// sigma_t = sigma_zz = K0 sigma_n, no shear in the surface's frame.
TEST(Solver, GeostaticStressBelowAnInclinedSurface)
{
  Scene s                    = block_scene();
  s.geostatic.enabled        = true;
  s.geostatic.unit_weight    = 6000;
  s.geostatic.k0             = 0.5;
  s.geostatic.surface_level  = 0.6;
  s.geostatic.surface_angle  = 30;
  MpmSolver solver(s);
  solver.initialise();
  const auto & P  = solver.points();
  const double a  = 30 * M_PI / 180, ca = std::cos(a), sa = std::sin(a);
  const double nx = -sa, ny = ca, tx = ca, ty = sa;
  ASSERT_GT(P.size(), 0u);
  for (std::size_t i = 0; i < P.size(); ++i)
    {
      const double d   = (0.6 + P.x[i] * std::tan(a) - P.y[i]) * ca; // > 0 in the block
      const double snn = nx * nx * P.sxx[i] + 2 * nx * ny * P.sxy[i] + ny * ny * P.syy[i];
      const double stt = tx * tx * P.sxx[i] + 2 * tx * ty * P.sxy[i] + ty * ty * P.syy[i];
      const double snt = nx * tx * P.sxx[i] + (nx * ty + ny * tx) * P.sxy[i] + ny * ty * P.syy[i];
      EXPECT_NEAR(snn, -6000 * d, 1e-9);
      EXPECT_NEAR(stt, -0.5 * 6000 * d, 1e-9);
      EXPECT_NEAR(snt, 0., 1e-9);
      EXPECT_NEAR(P.szz[i], -0.5 * 6000 * d, 1e-9);
    }
}

namespace
{
  /// The last data row of a series.csv as {column: value} (the first one
  /// with first = true).
  std::map<std::string, double> series_row(const std::string &path, const bool first = false)
  {
    std::ifstream f(path);
    std::string   header, line, last;
    std::getline(f, header);
    while (std::getline(f, line))
      if (!line.empty())
        {
          last = line;
          if (first)
            break;
        }
    std::map<std::string, double> row;
    std::stringstream             h(header), v(last);
    std::string                   name, value;
    while (std::getline(h, name, ',') && std::getline(v, value, ','))
      row[name] = std::stod(value);
    return row;
  }
} // namespace

// The front-toe probe of a block in free flight at 2 m/s: its foremost
// point moves by 2 t, and its velocity (the change between rows) is 2,
// also in the first row (the foremost point's own velocity there).
TEST(Solver, FrontProbeFollowsTheForemostPoint)
{
  Scene s                        = block_scene(1e6, 1000, 2.0);
  s.bodies[0].front_direction    = {{1, 0}};
  s.time.end_time                = 0.1;
  s.output.series_interval       = 0.01;
  s.output.directory             = "unit_front_probe";
  MpmSolver solver(s);
  ASSERT_EQ(solver.run(), 0);
  const auto row = series_row("unit_front_probe/series.csv");
  ASSERT_TRUE(row.count("block_front") && row.count("block_front_vel") && row.count("max_speed"));
  EXPECT_NEAR(row.at("block_front"), 2.0 * row.at("time"), 1e-9);
  EXPECT_NEAR(row.at("block_front_vel"), 2.0, 1e-6);
  EXPECT_NEAR(row.at("max_speed"), 2.0, 1e-9);
  const auto row0 = series_row("unit_front_probe/series.csv", true);
  EXPECT_EQ(row0.at("time"), 0.0);
  EXPECT_EQ(row0.at("block_front"), 0.0);
  EXPECT_NEAR(row0.at("block_front_vel"), 2.0, 1e-12);
}

// MUSL with a rigid body: the re-mapped velocity that L is built from takes
// the Geo-contact correction too. runout_rotated at h = 0.2 m to t = 1 s
// (slide on a rigid seabed, no separation, maximum-shear interface): USL
// and MUSL agree on the front and the interface work, and MUSL keeps its
// energy balance (before the fix its base compressed into the seabed every
// step: energy balance error 0.98 at 1 s, the front 80 % ahead).
TEST(Solver, MuslTakesTheRigidContactInItsRemappedVelocity)
{
  const std::string prm = std::string(GEOMPM_SOURCE_DIR) + "/prm/runout_rotated.prm";
  std::map<std::string, std::map<std::string, double>> rows;
  for (const std::string scheme : {"USL", "MUSL"})
    {
      const std::string dir = ::testing::TempDir() + "geompm_musl_contact_" + scheme;
      Scene s = read_scene(prm, {"Grid/Cell size=0.2", "Grid/Origin=-2, -0.2",
                                 "Grid/Number of cells=275, 29",
                                 "Bodies/seabed/Rectangle=-2, -0.2, 53, 0",
                                 "Time/End time=1", "MPM/Threads=1",
                                 "MPM/Update scheme=" + scheme, "Output/Progress interval=0"});
      s.output.directory = dir;
      MpmSolver solver(s);
      ASSERT_EQ(solver.run(), 0) << scheme;
      rows[scheme] = series_row(dir + "/series.csv");
    }
  const auto &usl = rows["USL"], &musl = rows["MUSL"];
  EXPECT_GT(usl.at("slide_front"), 1.0); // the slide moves (1.29 m at 1 s)
  EXPECT_NEAR(musl.at("slide_front"), usl.at("slide_front"), 0.03 * usl.at("slide_front"));
  // interface work: MUSL 38.1 kJ against USL's 34.6 kJ at 1 s (the two
  // schemes' strain rates differ near the base); before the fix 97.9 kJ
  EXPECT_NEAR(musl.at("interface_dissipation"), usl.at("interface_dissipation"),
              0.2 * usl.at("interface_dissipation"));
  // USL -0.6 %, MUSL +3.0 % (its L is not built from the v* that moves the
  // points, so the balance is not exact; +1.7 % at 5 s)
  EXPECT_LT(std::abs(usl.at("energy_balance_error")), 0.02);
  EXPECT_LT(std::abs(musl.at("energy_balance_error")), 0.05);
}

// Stop detection: a block at rest ends the run once it has stayed below
// the stop speed for the stop duration, long before the end time, and
// summary.json names the start of the rest.
TEST(Solver, StopDetectionEndsARunAtRest)
{
  Scene s                  = block_scene(1e6, 1000, 0.0);
  s.time.end_time          = 100;
  s.time.stop_speed        = 0.01;
  s.time.stop_duration     = 0.05;
  s.output.series_interval = 0.01;
  s.output.directory       = "unit_stop_detection";
  MpmSolver solver(s);
  ASSERT_EQ(solver.run(), 0);
  EXPECT_LT(solver.time(), 0.1);
  EXPECT_GE(solver.time(), 0.05);
  std::ifstream f("unit_stop_detection/summary.json");
  std::string   json((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  // the block is at rest from the start; the first check falls at the
  // first series row, the first step at or after t = 0.01 s (steps of
  // 0.4 h / c_p = 1.15 ms)
  const auto at = json.find("\"stop_time\": ");
  ASSERT_NE(at, std::string::npos) << json;
  const double stop_time = std::stod(json.substr(at + 13));
  EXPECT_GE(stop_time, 0.01) << json;
  EXPECT_LT(stop_time, 0.01 + solver.stable_time_step()) << json;
}

// Stop measure = fronts: a probed block at rest ends the run although a
// second body (no probe) still moves at 0.2 m/s; the points criterion
// follows that body to the end time.
TEST(Solver, StopOnFrontsIgnoresMotionBehindTheFront)
{
  for (const bool fronts : {true, false})
    {
      Scene s                 = block_scene(1e6, 1000, 0.0);
      s.bodies[0].outline     = {{{0.1, 0.1}}, {{0.3, 0.1}}, {{0.3, 0.2}}, {{0.1, 0.2}}};
      s.bodies[0].front_direction = {{1, 0}};
      BodySpec flyer          = s.bodies[0];
      flyer.name              = "flyer";
      flyer.outline           = {{{0.6, 0.2}}, {{0.8, 0.2}}, {{0.8, 0.3}}, {{0.6, 0.3}}};
      flyer.initial_velocity  = {{"0", "0.2"}};
      flyer.front_direction   = {{0, 0}};
      s.bodies.push_back(flyer);
      s.time.end_time          = 0.2;
      s.time.stop_speed        = 0.01;
      s.time.stop_duration     = 0.05;
      s.time.stop_on_fronts    = fronts;
      s.output.series_interval = 0.01;
      s.output.directory       = fronts ? "unit_stop_fronts" : "unit_stop_points";
      MpmSolver solver(s);
      ASSERT_EQ(solver.run(), 0);
      if (fronts)
        {
          // rest from the second row (t = 0.01: the first has no front speed)
          EXPECT_LT(solver.time(), 0.1);
          EXPECT_GE(solver.time(), 0.06 - 1e-9);
          const auto row = series_row("unit_stop_fronts/series.csv");
          EXPECT_NEAR(row.at("max_speed"), 0.2, 1e-6); // the flyer still moves
          EXPECT_LT(std::abs(row.at("block_front_vel")), 1e-9);
        }
      else
        EXPECT_NEAR(solver.time(), 0.2, 1e-9);
    }
}

// The energy guard: a stretching elastic block has a small energy balance
// error (the time integration); a limit below it stops the run at the
// first series row as unstable, naming the step and the fastest point,
// and a limit above it lets the run complete.
TEST(Solver, EnergyGuardStopsARunWhoseBalanceErrorExceedsTheLimit)
{
  for (const double limit : {1e-12, 0.5})
    {
      Scene s                        = block_scene(1e6, 1000, 0.0);
      s.bodies[0].initial_velocity   = {{"0.5*(x-0.5)", "0"}};
      s.time.end_time                = 0.05;
      s.output.series_interval       = 0.01;
      s.mpm.maximum_energy_error     = limit;
      s.output.directory             = limit < 1e-6 ? "unit_energy_guard" : "unit_energy_ok";
      MpmSolver solver(s);
      if (limit < 1e-6)
        {
          EXPECT_EQ(solver.run(), 3);
          EXPECT_LT(solver.time(), 0.02);
          std::ifstream f("unit_energy_guard/summary.json");
          std::string json((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
          EXPECT_NE(json.find("\"unstable\""), std::string::npos) << json;
          EXPECT_NE(json.find("exceeds MPM/Maximum energy error"), std::string::npos) << json;
          EXPECT_NE(json.find("the fastest point"), std::string::npos) << json;
        }
      else
        {
          EXPECT_EQ(solver.run(), 0);
          EXPECT_NEAR(solver.time(), 0.05, 1e-9);
          const auto row = series_row("unit_energy_ok/series.csv");
          // the error the guard saw at 1e-12 is real but below 0.5 (-0.31
          // at 0.05 s: a block of 4 x 2 cells with free faces)
          EXPECT_GT(std::abs(row.at("energy_balance_error")), 1e-12);
          EXPECT_LT(std::abs(row.at("energy_balance_error")), 0.5);
        }
    }
}

// Inflow through the left face and outflow through the right one: a block
// fed at v0 = 1 m/s moves in free flight; the mass fed in follows
// rho H0 v0 t to within one column of points, the mass deleted at the free
// right face follows rho H0 v0 (t - t_reach), the mass inside is their
// balance to round-off, and a newly fed point starts with the body's
// (here geostatic) stress and the inflow velocity.
TEST(Solver, InflowFeedsAndOutflowRemovesMass)
{
  Scene s                      = block_scene(1e6, 1000, 1.0);
  s.bodies[0].outline          = {{{0.0, 0.0}}, {{0.4, 0.0}}, {{0.4, 0.2}}, {{0.0, 0.2}}};
  s.bodies[0].inflow_velocity  = 1.0;
  s.bodies[0].inflow_base      = 0.0;
  s.bodies[0].inflow_thickness = 0.2;
  s.geostatic.enabled          = true;
  s.geostatic.unit_weight      = 100; // small: the free block hardly deforms
  s.geostatic.surface_level    = 0.2;
  s.time.end_time              = 0.8;
  MpmSolver solver(s);
  solver.initialise();
  const double rho = 1000, H0 = 0.2, v0 = 1, spacing = 0.05;
  const auto   m0  = solver.totals().mass;
  EXPECT_NEAR(m0, rho * 0.4 * H0, 1e-9);
  std::uint32_t max_id = 0;
  for (auto id : solver.points().id)
    max_id = std::max(max_id, id);
  bool checked_new_point = false;
  while (solver.time() < s.time.end_time - 1e-12)
    {
      solver.advance();
      const auto &P = solver.points();
      for (std::size_t i = 0; i < P.size() && !checked_new_point; ++i)
        if (P.id[i] > max_id)
          {
            // fed this step: the face's column, v0, and sigma_yy = -gamma (0.2 - y)
            EXPECT_LT(P.x[i], spacing * 1.5 + v0 * 0.01);
            EXPECT_DOUBLE_EQ(P.vx[i], v0);
            EXPECT_NEAR(P.syy[i], -100 * (0.2 - P.y[i]), 1e-6);
            checked_new_point = true;
          }
      const auto t = solver.totals();
      EXPECT_NEAR(t.mass, m0 + t.mass_in - t.mass_out, 1e-9 * m0);
      // a point that crossed the free face is counted out at once and kept,
      // inert (zero mass) and inside the grid, until the next sort removes it
      std::size_t inert = 0;
      for (std::size_t i = 0; i < P.size(); ++i)
        {
          EXPECT_LE(P.x[i], 1.0) << "point " << P.id[i] << " left the grid";
          inert += P.mass[i] <= 0;
        }
      EXPECT_LE(inert, 4u * 20u) << "retired points must go at the next sort";
      if (std::abs(solver.time() - 0.5) < 0.005)
        {
          EXPECT_NEAR(t.mass_in, rho * H0 * v0 * solver.time(), rho * H0 * spacing * 1.01);
        }
    }
  EXPECT_TRUE(checked_new_point);
  const auto t = solver.totals();
  // the block's front reaches the right face (x = 1) at t = 0.6 s
  EXPECT_NEAR(t.mass_out, rho * H0 * v0 * (0.8 - 0.6), rho * H0 * spacing * 1.01);
  EXPECT_NEAR(t.mass_in, rho * H0 * v0 * 0.8, rho * H0 * spacing * 1.01);
  EXPECT_LT(std::abs(t.balance_error), 0.01);
}

// Threads: the softening T-bar, its maximum-shear interface at alpha times
// the soil's current strength (nodal_strength, summed per thread), with the
// bar at mid-depth so that the two threads' point ranges split the bar's
// nodes. One and two threads give the same reaction and interface work to
// round-off (their sums differ only in order).
TEST(Solver, TwoThreadsGiveTheOneThreadSofteningTBar)
{
  const std::string prm = std::string(GEOMPM_SOURCE_DIR) + "/prm/tbar_softening.prm";
  std::map<unsigned, std::map<std::string, double>> rows;
  double softest = 1e30;
  for (const unsigned threads : {1u, 2u})
    {
      const std::string dir = ::testing::TempDir() + "geompm_threads_tbar_" + std::to_string(threads);
      Scene s = read_scene(prm, {"Grid/Number of cells=50, 94", "Grid/Cell size=0.004",
                                 "Bodies/tbar/Center=0, 0.18",
                                 "Bodies/tbar/Velocity function=0; -0.04", "Time/End time=0.25",
                                 "MPM/Threads=" + std::to_string(threads),
                                 "Output/Progress interval=0"});
      s.output.directory = dir;
      MpmSolver solver(s);
      ASSERT_EQ(solver.run(), 0) << threads;
      rows[threads] = series_row(dir + "/series.csv");
      if (threads == 2)
        for (const double su : solver.point_strengths())
          softest = std::min(softest, su);
    }
  // the bar has gone 0.25 D down and softened the soil at its face
  EXPECT_LT(softest, 0.9 * 3000.);
  const auto &one = rows[1], &two = rows[2];
  EXPECT_GT(one.at("tbar_Ny"), 5.);
  EXPECT_NEAR(two.at("tbar_Ny"), one.at("tbar_Ny"), 1e-9 * one.at("tbar_Ny"));
  EXPECT_NEAR(two.at("interface_dissipation"), one.at("interface_dissipation"),
              1e-9 * one.at("interface_dissipation"));
}

namespace
{
  /// A block of one point per cell (each point alone in its cell), at rest
  /// under a uniform pressure of 1 kPa but for one point at 11 kPa, after
  /// one step of 1e-12 s (too short for its forces to move anything) with
  /// the given volumetric averaging; returns the solver.
  std::unique_ptr<MpmSolver> one_point_pressure_step(VolumetricAveraging averaging,
                                                     unsigned threads, std::size_t &peak)
  {
    Scene s                     = block_scene(1e6, 1000, 0);
    s.bodies[0].points_per_cell = 1;
    s.mpm.volumetric_averaging  = averaging;
    s.mpm.threads               = threads;
    s.time.fixed_time_step      = 1e-12;
    auto solver                 = std::make_unique<MpmSolver>(s);
    solver->initialise();
    auto &P = solver->points();
    // the point of the cell [0.4, 0.5] x [0.3, 0.4], in the block's top row
    for (std::size_t p = 0; p < P.size(); ++p)
      if (std::abs(P.x[p] - 0.45) < 1e-9 && std::abs(P.y[p] - 0.35) < 1e-9)
        peak = p;
    for (std::size_t p = 0; p < P.size(); ++p)
      P.sxx[p] = P.syy[p] = P.szz[p] = p == peak ? -11e3 : -1e3;
    solver->advance();
    return solver;
  }
} // namespace

TEST(Solver, NodalAveragingReachesAPointAloneInItsCell)
{
  // The cell form cannot change the pressure of a point alone in its cell;
  // the nodal form takes it towards its neighbours', keeps sum V p (the
  // shape functions are a partition of unity), and counts the volumetric
  // elastic energy it removes, sum V (p^2 - pbar^2)/(2K) > 0.
  std::size_t peak = 8;
  const auto  cell = one_point_pressure_step(VolumetricAveraging::cell, 1, peak);
  const auto &C    = cell->points();
  ASSERT_EQ(C.size(), 8u); // 4 x 2 cells of one point
  ASSERT_LT(peak, C.size());
  EXPECT_NEAR(C.sxx[peak], -11e3, 1e-3);
  EXPECT_NEAR(cell->totals().averaging_dissipation, 0., 1e-15);

  const auto  nodal = one_point_pressure_step(VolumetricAveraging::nodal, 1, peak);
  const auto &P     = nodal->points();
  double      before = 0, after = 0, lost = 0;
  const double K      = 1e6 / (3 * (1 - 2 * 0.25)); // E/(3(1 - 2 nu))
  for (std::size_t p = 0; p < P.size(); ++p)
    {
      const double own   = p == peak ? -11e3 : -1e3;
      const double pbar  = (P.sxx[p] + P.syy[p] + P.szz[p]) / 3.;
      before += P.volume[p] * own;
      after += P.volume[p] * pbar;
      lost += P.volume[p] * (own * own - pbar * pbar) / (2 * K);
      EXPECT_LT(pbar, -1e3 + 1e-3) << p; // no point less compressed than the rest
    }
  // at the cell centre (l_p = h/2) a point weights its four corner nodes by
  // 1/4: the two below it average four points, (-11 - 3 x 1)/4 kPa, the two
  // on the block's top face two points, (-11 - 1)/2 kPa
  EXPECT_NEAR(P.sxx[peak], 0.25 * (2 * -3.5e3 + 2 * -6e3), 1e-3);
  EXPECT_NEAR(after, before, 1e-9 * std::abs(before));
  EXPECT_GT(lost, 0.);
  EXPECT_NEAR(nodal->totals().averaging_dissipation, lost, 1e-9 * lost);

  // two threads split the points and sum their nodes: the same result
  std::size_t peak2 = 8;
  const auto  two   = one_point_pressure_step(VolumetricAveraging::nodal, 2, peak2);
  ASSERT_EQ(peak2, peak);
  for (std::size_t p = 0; p < P.size(); ++p)
    EXPECT_NEAR(two->points().sxx[p], P.sxx[p], 1e-9) << p;
}

// Density scaling s multiplies the inertia by s while gravity keeps the
// true weight (theory 4, 6). The scheme then conserves the energy of the
// scaled inertia: the kinetic energy and every kinetic loss (here the PIC
// share of the transfer) are counted with the inertial mass s m, and the
// balance closes as at s = 1. (Counting the transfer loss with the true
// mass, as the code once did, left -3.1 % at s = 100 in a collapsing
// column, against -0.09 % at s = 1.) With time scaled by sqrt(s) the
// scaled run is the s = 1 run (gravity g/s on the inertia s m): the same
// energies and the same balance error, -0.51 % (the time integration of
// this coarse column, 8 x 8 cells, the wall losses booked exactly, theory
// 6), where the transfer loss alone is above 2 % of the work of gravity.
// The series' mass is the true mass.
TEST(Solver, DensityScalingKeepsTheEnergyBalanceInTheInertialMass)
{
  std::vector<double> errors;
  for (const double scaling : {1., 100.})
    {
      Scene s            = block_scene(1e6, 1000, 0.0);
      s.grid.n_cells     = {{24, 12}};
      s.grid.boundary    = {{BoundaryType::slip, BoundaryType::free, BoundaryType::fixed,
                             BoundaryType::free}};
      s.gravity          = {{0, -9.81}};
      s.materials[0].type           = MaterialType::von_mises;
      s.materials[0].shear_strength = 2000;
      s.bodies[0].outline = {{{0.0, 0.0}}, {{0.8, 0.0}}, {{0.8, 0.8}}, {{0.0, 0.8}}};
      s.mpm.flip_fraction   = 0.95;
      s.mpm.density_scaling = scaling;
      s.time.end_time       = 0.5 * std::sqrt(scaling);
      s.output.series_interval = 0.1 * std::sqrt(scaling);
      s.output.directory = scaling > 1 ? "unit_scaling_100" : "unit_scaling_1";
      MpmSolver solver(s);
      ASSERT_EQ(solver.run(), 0);
      const auto t = solver.totals();
      EXPECT_NEAR(t.mass, 1000 * 0.64, 1e-9 * 640) << "the true mass, at s = " << scaling;
      EXPECT_GT(t.transfer_dissipation, 0.02 * t.gravity_work) << "the PIC share is to matter";
      EXPECT_LT(std::abs(t.balance_error), 0.01) << "s = " << scaling;
      errors.push_back(t.balance_error);
    }
  EXPECT_NEAR(errors[1], errors[0], 1e-6) << "s = 100 is the s = 1 run in scaled time";
}
