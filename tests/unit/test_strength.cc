// Strength laws (SPEC 4): s_u = s_u0(z) R(gamma_dot) D(xi). A single
// material point is driven through the same kernel the MPM solver calls per
// point: RateClock::begin_step once per step, then step_strength() and
// VonMisesModel::update() with that strength.

#include <geompm/material/constitutive.h>
#include <geompm/material/strength.h>
#include <geompm/mpm/mpm_solver.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace geompm;

namespace
{
  constexpr double tight = 1e-12;

  MaterialSpec clay(const StrengthLaw &law, double su = 3000, double G_over_su = 100)
  {
    MaterialSpec m;
    m.type           = MaterialType::von_mises;
    m.density        = 1600;
    m.shear_strength = su;
    m.shear_modulus  = G_over_su * su;
    m.poisson_ratio  = 0.49;
    m.strength       = law;
    return m;
  }

  /// One material point: its stress, xi and rate history, stepped exactly
  /// as MpmSolver's update_state steps a point.
  struct Point
  {
    StrengthLaw        law;
    VonMisesModel      vm;
    RateClock          clock;
    std::vector<float> buffer;
    double             state = 0, xi = 0, y0 = 0;
    double             s[4]  = {0, 0, 0, 0};
    double             last_su = 0, last_dxi = 0;

    explicit Point(const MaterialSpec &m, double y = 0)
      : law(m.strength_law())
      , vm(m)
      , clock(law)
      , buffer(law.window_steps, 0.f)
      , y0(y)
    {}
    /// One step with velocity gradient L over dt; returns the s_u used.
    double step(const double L[4], const double dt)
    {
      if (law.needs_rate_history())
        clock.begin_step(dt);
      last_su  = law.is_uniform_constant() ?
                   vm.su :
                   step_strength(law, clock, L, dt, y0, xi, buffer.data(), 1, &state);
      last_dxi = vm.update(L, dt, s, last_su);
      xi += last_dxi;
      return last_su;
    }
    double rate() const { return clock.average(state); }
  };

  StrengthLaw rate_law(RateLaw r, unsigned n_t = 10)
  {
    StrengthLaw l;
    l.rate_law       = r;
    l.mu             = 0.2;
    l.beta           = r == RateLaw::power ? 0.1 : 0.3;
    l.eta            = 0.5;
    l.reference_rate = 3e-6;
    l.window_steps   = n_t;
    return l;
  }

  /// Simple shear v_x = g y.
  std::array<double, 4> simple_shear(double g) { return {{0, g, 0, 0}}; }
  /// Isochoric pure shear D = diag(e, -e): maximum shear rate 2e.
  std::array<double, 4> pure_shear(double e) { return {{e, 0, 0, -e}}; }
} // namespace

TEST(StrengthLaw, DepthProfileIsSumPlusGradientTimesDepth)
{
  StrengthLaw l;
  l.s_um     = 2000;
  l.gradient = 1200;
  l.datum    = 1.0;
  EXPECT_NEAR(l.initial_strength(0.25), 2000 + 1200 * 0.75, tight * 2900);
  EXPECT_NEAR(l.initial_strength(-3.0), 2000 + 1200 * 4.0, tight * 6800);
  EXPECT_EQ(l.initial_strength(1.5), 2000.); // above the datum: z clamped at 0
  EXPECT_FALSE(l.is_uniform_constant());
  // through the kernel: no rate law, no softening -> s_u0(y0) only
  const MaterialSpec m = clay(l, 2000);
  Point              p(m, 0.25);
  const auto         L = simple_shear(1e-3);
  EXPECT_NEAR(p.step(L.data(), 1.0), 2900., tight * 2900);
  l.gradient = 0;
  EXPECT_TRUE(l.is_uniform_constant());
  EXPECT_FALSE(l.needs_rate_history());
  EXPECT_FALSE(l.needs_softening());
}

TEST(StrengthLaw, MaximumShearStrainIncrement)
{
  const double dt = 0.5;
  const auto   ss = simple_shear(0.3);
  EXPECT_NEAR(max_shear_strain_increment(ss.data(), dt), 0.3 * dt, tight);
  const auto ps = pure_shear(0.2);
  EXPECT_NEAR(max_shear_strain_increment(ps.data(), dt), 0.4 * dt, tight);
  // principal rates 3 and -1, rotated by 0.3 rad, plus a spin: 4 dt
  const double c = std::cos(0.3), s = std::sin(0.3), w = 0.7;
  const double dxx = 3 * c * c - s * s, dyy = 3 * s * s - c * c, dxy = 4 * c * s;
  const double L[4] = {dxx, dxy + w, dxy - w, dyy};
  EXPECT_NEAR(max_shear_strain_increment(L, dt), 4 * dt, tight * 4);
  // both in-plane rates positive: eps_3 is D_zz = 0, gamma = eps_1 dt
  const double Ld[4] = {0.5, 0, 0, 0.2};
  EXPECT_NEAR(max_shear_strain_increment(Ld, dt), 0.5 * dt, tight);
  const double Lc[4] = {-0.5, 0, 0, -0.2}; // both negative: gamma = -eps_3 dt
  EXPECT_NEAR(max_shear_strain_increment(Lc, dt), 0.5 * dt, tight);
}

TEST(StrengthLaw, RateFactorFormulas)
{
  const double ref = 3e-6;
  const auto   lg = rate_law(RateLaw::log), pw = rate_law(RateLaw::power),
             hb = rate_law(RateLaw::herschel_bulkley);
  EXPECT_NEAR(lg.rate_factor(1000 * ref), 1.6, tight);
  EXPECT_NEAR(pw.rate_factor(1000 * ref), 1.9952623149688797, tight);
  EXPECT_NEAR(hb.rate_factor(1000 * ref), 4.971641173621407, tight * 5);
  // the floor at gamma_dot_ref (log, power) ...
  EXPECT_EQ(lg.rate_factor(0.1 * ref), 1.);
  EXPECT_EQ(pw.rate_factor(0.1 * ref), 1.);
  EXPECT_EQ(lg.rate_factor(0.), 1.);
  // ... and none for Herschel-Bulkley: R(0) = 1, R(ref) = 1 + eta
  EXPECT_NEAR(hb.rate_factor(0.1 * ref), 1.2505936168136362, tight);
  EXPECT_EQ(hb.rate_factor(0.), 1.);
  EXPECT_NEAR(hb.rate_factor(ref), 1.5, tight);
  EXPECT_EQ(StrengthLaw().rate_factor(1e3), 1.);
}

TEST(StrengthLaw, SofteningFactor)
{
  StrengthLaw l;
  l.remoulded_ratio = 0.2;
  EXPECT_FALSE(l.needs_softening()); // xi95 = inf
  EXPECT_EQ(l.softening_factor(100.), 1.);
  l.xi95 = 10;
  EXPECT_TRUE(l.needs_softening());
  EXPECT_EQ(l.softening_factor(0.), 1.);
  EXPECT_NEAR(l.softening_factor(10.), 0.2 + 0.8 * std::exp(-3.), tight);
  EXPECT_NEAR(l.softening_factor(10.), 0.23982965469429118, tight);
  EXPECT_NEAR(l.softening_factor(1000.), 0.2, tight);
  l.remoulded_ratio = 1;
  EXPECT_FALSE(l.needs_softening());
}

// Driven at a constant rate in simple and in pure shear through the
// kernel, the point yields at s_u0 R(gamma_dot) for each law, with the
// floor at gamma_dot_ref for the log and power laws.
TEST(StrengthKernel, YieldStrengthFollowsEachRateLaw)
{
  const double ref = 3e-6, su0 = 3000, dt = 1.0;
  struct Case
  {
    RateLaw law;
    double  rate_over_ref, R;
  };
  const Case cases[] = {{RateLaw::log, 1000, 1.6},
                        {RateLaw::log, 0.1, 1.0},
                        {RateLaw::power, 1000, 1.9952623149688797},
                        {RateLaw::power, 0.1, 1.0},
                        {RateLaw::herschel_bulkley, 1000, 4.971641173621407},
                        {RateLaw::herschel_bulkley, 0.1, 1.2505936168136362}};
  for (const auto &c : cases)
    for (const bool pure : {false, true})
      {
        const double gdot = c.rate_over_ref * ref;
        // strain to well beyond yield: G = 100 s_u0, R <= 5
        const int    n    = 30;
        const double step_gamma = 0.2 / n;
        const double dtc        = gdot > 0 ? step_gamma / gdot : dt;
        Point        p(clay(rate_law(c.law, 10), su0));
        const auto   L = pure ? pure_shear(0.5 * gdot) : simple_shear(gdot);
        for (int k = 0; k < n; ++k)
          p.step(L.data(), dtc);
        SCOPED_TRACE(std::string(pure ? "pure" : "simple") + " shear, law " +
                     std::to_string(int(c.law)) + ", rate/ref " + std::to_string(c.rate_over_ref));
        ASSERT_GT(p.last_dxi, 0.); // yielding
        // exactly the law at the windowed rate (the increments are stored
        // as floats; the window of equal floats / N dt is exact)
        const double g_stored = double(float(gdot * dtc)) / dtc;
        EXPECT_NEAR(p.rate(), g_stored, tight * gdot);
        const double su = su0 * p.law.rate_factor(g_stored);
        EXPECT_NEAR(p.last_su, su, tight * su);
        EXPECT_NEAR(sqrt_j2(p.s), su, tight * su);
        // and the hand-computed factor (to the float rounding of the rate)
        EXPECT_NEAR(sqrt_j2(p.s) / su0, c.R, 1e-7);
      }
}

// N_t = 10; the rate changes at step 3 and dt alternates. While k <= N_t
// the average is sum(dgamma)/sum(dt) of all k steps so far (window) or the
// mean of the k rates (exponential); after that the last N_t steps.
TEST(StrengthKernel, MovingAverageStartUpAndWindow)
{
  const unsigned n_t = 10;
  for (const auto avg : {RateAveraging::window, RateAveraging::exponential})
    {
      StrengthLaw law    = rate_law(RateLaw::log, n_t);
      law.reference_rate = 1. / 1024; // dyadic rates, all above it
      law.averaging      = avg;
      Point               p(clay(law));
      std::vector<double> dg, dts, rates;
      for (unsigned k = 1; k <= 40; ++k)
        {
          const double rate = k < 3 ? 0.125 : (k < 25 ? 0.5 : 0.25);
          const double dt   = k % 2 ? 0.5 : 0.25;
          const auto   L    = simple_shear(rate);
          const double su   = p.step(L.data(), dt);
          dg.push_back(rate * dt);
          dts.push_back(dt);
          rates.push_back(rate);
          double expected;
          if (avg == RateAveraging::window)
            {
              double sg = 0, st = 0;
              for (unsigned i = k > n_t ? k - n_t : 0; i < k; ++i)
                {
                  sg += dg[i];
                  st += dts[i];
                }
              expected = sg / st;
            }
          else if (k <= n_t)
            {
              expected = 0;
              for (double r : rates)
                expected += r;
              expected /= k;
            }
          else
            expected = -1; // checked below against the recursion
          SCOPED_TRACE("step " + std::to_string(k));
          if (expected >= 0)
            {
              EXPECT_NEAR(p.rate(), expected, tight * expected);
              const double su_expected = 3000 * (1 + 0.2 * std::log10(expected * 1024));
              EXPECT_NEAR(su, su_expected, tight * su_expected);
            }
        }
      if (avg == RateAveraging::window)
        {
          // steps 31..40 all at 0.25 /s
          EXPECT_NEAR(p.rate(), 0.25, tight);
        }
      else
        {
          // closed form of g <- g + (g_k - g)/N_t after step N_t: the mean
          // at k = 10 is (2 x 0.125 + 8 x 0.5)/10 = 0.425; 14 steps at 0.5
          // then 16 at 0.25 relax it by (1 - 1/N_t) per step
          const double g24 = 0.5 - (0.5 - 0.425) * std::pow(0.9, 14);
          const double g   = 0.25 + (g24 - 0.25) * std::pow(0.9, 16);
          EXPECT_NEAR(p.rate(), g, tight * g);
          EXPECT_GT(std::abs(p.rate() - 0.25), 1e-3); // not the window's value
        }
    }
}

// The window's running sum is rebuilt from the buffer every N_t steps;
// over many refreshes it stays the exact windowed mean of varying rates.
TEST(StrengthKernel, WindowStaysExactOverManyRefreshes)
{
  const unsigned n_t  = 7;
  StrengthLaw    law  = rate_law(RateLaw::log, n_t);
  law.reference_rate  = 1. / 4096;
  Point               p(clay(law));
  std::vector<double> dg, dts;
  const double        rates[] = {0.5, 0.125, 2.0, 0.25, 1.0, 0.0625};
  for (unsigned k = 1; k <= 100; ++k)
    {
      const double rate = rates[(k * 7) % 6];
      const double dt   = (k % 3 == 0) ? 0.125 : 0.25;
      const auto   L    = simple_shear(rate);
      p.step(L.data(), dt);
      dg.push_back(rate * dt);
      dts.push_back(dt);
      double sg = 0, st = 0;
      for (unsigned i = k > n_t ? k - n_t : 0; i < k; ++i)
        {
          sg += dg[i];
          st += dts[i];
        }
      ASSERT_NEAR(p.rate(), sg / st, tight * sg / st) << "step " << k;
    }
}

// Several points sharing one slot-major buffer (slot i of point q at
// i * n + q, as in the solver's PointStore) keep separate exact windows.
TEST(StrengthKernel, SlotMajorBufferOfSeveralPoints)
{
  const unsigned     n_t = 5, n = 3;
  StrengthLaw        law = rate_law(RateLaw::log, n_t);
  law.reference_rate     = 1. / 4096;
  law.s_um               = 3000;
  RateClock          clock(law);
  std::vector<float> buffer(n_t * n, 0.f);
  double             state[n] = {0, 0, 0};
  std::vector<double> dg[n];
  const double        dt = 0.25;
  for (unsigned k = 1; k <= 23; ++k)
    {
      clock.begin_step(dt);
      for (unsigned q = 0; q < n; ++q)
        {
          const double rate = 0.125 * (1 + q) * (1 + (k * (q + 2)) % 4);
          const auto   L    = simple_shear(rate);
          const double su = step_strength(law, clock, L.data(), dt, 0., 0., buffer.data() + q, n,
                                          &state[q]);
          dg[q].push_back(rate * dt);
          double sg = 0;
          unsigned m = 0;
          for (unsigned i = k > n_t ? k - n_t : 0; i < k; ++i, ++m)
            sg += dg[q][i];
          const double g = sg / (m * dt);
          ASSERT_NEAR(clock.average(state[q]), g, tight * g) << "step " << k << " point " << q;
          const double expected = 3000 * (1 + 0.2 * std::log10(g * 4096));
          ASSERT_NEAR(su, expected, tight * expected);
        }
    }
}

// Large increments leave round-off in the add/subtract running sum; the
// rebuild every N_t steps removes it, so once the window holds only small
// increments the average is again exact (the floats of the window summed).
TEST(StrengthKernel, WindowRefreshRemovesRoundOff)
{
  const unsigned n_t = 7;
  StrengthLaw    law = rate_law(RateLaw::log, n_t);
  Point          p(clay(law));
  const double   dt = 0.1;
  std::vector<float> stored;
  for (unsigned k = 1; k <= 400; ++k)
    {
      // first 20 steps: increments 12 decades apart, whose sum in double
      // loses the small ones; then small ones only
      const double small = 1.1e-6 * (1 + 0.7 * (k % 3));
      const double rate  = k <= 20 && k % 2 ? 1.37e6 * (1 + 0.3 * (k % 5)) : small;
      const auto   L    = simple_shear(rate);
      p.step(L.data(), dt);
      stored.push_back(float(rate * dt));
      if (k < 20 + 2 * n_t)
        continue;
      double sum = 0;
      for (unsigned i = k - n_t; i < k; ++i)
        sum += double(stored[i]);
      double st = 0;
      for (unsigned i = 0; i < n_t; ++i)
        st += dt;
      ASSERT_NEAR(p.rate(), sum / st, 1e-13 * sum / st) << "step " << k;
    }
}

// After many steps at a constant rate (and a different start), the exact
// window and the exponential average give the same strength.
TEST(StrengthKernel, WindowAndExponentialAgreeAtConstantRate)
{
  const double rate = 3e-3;
  double       su[2], g[2];
  for (const auto avg : {RateAveraging::window, RateAveraging::exponential})
    {
      StrengthLaw law = rate_law(RateLaw::log, 200);
      law.averaging   = avg;
      Point      p(clay(law));
      const auto fast = simple_shear(30 * rate), steady = simple_shear(rate);
      for (int k = 0; k < 3; ++k)
        p.step(fast.data(), 1e-3);
      for (int k = 0; k < 10000; ++k)
        p.step(steady.data(), 1e-3);
      const int i = avg == RateAveraging::window ? 0 : 1;
      su[i]       = p.last_su;
      g[i]        = p.rate();
    }
  // the window holds float increments: equal to 1e-7 of the rate
  EXPECT_NEAR(g[0], rate, 1e-7 * rate);
  EXPECT_NEAR(g[1], rate, 1e-10 * rate);
  EXPECT_NEAR(su[0], su[1], 1e-8 * su[1]);
  EXPECT_NEAR(su[1], 3000 * (1 + 0.2 * std::log10(rate / 3e-6)), 1e-10 * su[1]);
}

// Strain softening: the strength of a step is s_u0 D(xi) with the xi at the
// start of the step, and it tends to delta_rem s_u0 once xi >> xi95.
TEST(StrengthKernel, SofteningTowardsRemouldedStrength)
{
  StrengthLaw law;
  law.remoulded_ratio = 0.2;
  law.xi95            = 0.05;
  const double su0    = 3000;
  Point        p(clay(law, su0));
  const auto   L = simple_shear(1.0);
  for (int k = 0; k < 4000; ++k) // gamma = 2 = 40 xi95
    {
      const double xi0 = p.xi;
      const double su  = p.step(L.data(), 5e-4);
      EXPECT_NEAR(su, su0 * law.softening_factor(xi0), tight * su0);
      if (p.last_dxi > 0)
        {
          ASSERT_NEAR(sqrt_j2(p.s), su, tight * su0) << "step " << k;
        }
    }
  EXPECT_GT(p.xi, 30 * law.xi95);
  EXPECT_NEAR(sqrt_j2(p.s), 0.2 * su0, tight * su0);
  EXPECT_NEAR(p.last_su, 0.2 * su0, tight * su0);
  // D(xi95) = delta_rem + (1 - delta_rem) e^-3 through the kernel
  Point      q(clay(law, su0));
  const auto L0 = simple_shear(0.);
  q.xi          = law.xi95;
  EXPECT_NEAR(q.step(L0.data(), 1.0), su0 * (0.2 + 0.8 * std::exp(-3.)), tight * su0);
}

// Rate and softening together: s_u0(z) R D.
TEST(StrengthKernel, RateSofteningAndDepthCombine)
{
  StrengthLaw law     = rate_law(RateLaw::log, 5);
  law.gradient        = 1000;
  law.datum           = 2.0;
  law.remoulded_ratio = 0.5;
  law.xi95            = 1.0;
  Point      p(clay(law, 2000), 1.5);
  const auto L = pure_shear(0.5 * 3e-3); // gamma_dot = 3e-3 = 1000 ref
  p.xi         = 0.5;
  const double su  = p.step(L.data(), 1.0);
  const double g   = double(float(3e-3)) / 1.0;
  const double expected = (2000 + 1000 * 0.5) * (1 + 0.2 * std::log10(g / 3e-6)) *
                          (0.5 + 0.5 * std::exp(-1.5));
  EXPECT_NEAR(su, expected, tight * expected);
}

// The slot-major rate buffer (slot j of point i at j * size() + i) moves
// with its points when the store is permuted (sorting), also when points
// are dropped, and a point added later gets a zero history.
TEST(StrengthStore, PermuteCarriesRateHistory)
{
  PointStore P;
  for (unsigned i = 0; i < 9; ++i)
    P.push_back(i, 0, 1, 1, 0, 0, true, false);
  P.enable_rate_history(3);
  ASSERT_EQ(P.rate_buffer.size(), 27u);
  for (unsigned i = 0; i < 9; ++i)
    {
      P.rate_state[i] = 100. + i;
      for (unsigned j = 0; j < 3; ++j)
        P.rate_buffer[j * 9 + i] = float(10 * i + j);
    }
  P.push_back(9, 0, 1, 1, 0, 0, true, false); // added after: zero history
  ASSERT_EQ(P.rate_buffer.size(), 30u);
  ASSERT_EQ(P.rate_state.size(), 10u);
  for (unsigned i = 0; i < 10; ++i)
    for (unsigned j = 0; j < 3; ++j)
      ASSERT_EQ(P.rate_buffer[j * 10 + i], i < 9 ? float(10 * i + j) : 0.f);
  EXPECT_EQ(P.rate_state[9], 0.);
  P.rate_state[9] = 109;
  for (unsigned j = 0; j < 3; ++j)
    P.rate_buffer[j * 10 + 9] = float(90 + j);
  // reverse order, dropping points 2 and 5
  std::vector<std::uint32_t> order;
  for (int i = 9; i >= 0; --i)
    if (i != 2 && i != 5)
      order.push_back(std::uint32_t(i));
  std::vector<double> scratch;
  P.permute(order, scratch);
  ASSERT_EQ(P.size(), 8u);
  ASSERT_EQ(P.rate_buffer.size(), 24u);
  for (unsigned n = 0; n < P.size(); ++n)
    {
      const unsigned i = P.id[n];
      EXPECT_EQ(i, order[n]);
      EXPECT_EQ(P.rate_state[n], 100. + i);
      for (unsigned j = 0; j < 3; ++j)
        EXPECT_EQ(P.rate_buffer[j * 8 + n], float(10 * i + j));
    }
}

namespace
{
  Scene shear_block(const StrengthLaw &law)
  {
    Scene s;
    s.name           = "strength";
    s.grid.origin    = {{0, 0}};
    s.grid.n_cells   = {{12, 8}};
    s.grid.cell_size = 0.1;
    s.grid.boundary  = {{BoundaryType::slip, BoundaryType::slip, BoundaryType::fixed,
                         BoundaryType::free}};
    s.time.end_time  = 10;
    s.time.cfl       = 0.4;
    s.mpm.threads    = 1;
    MaterialSpec m   = clay(law, 1000, 100);
    m.name           = "clay";
    s.materials      = {m};
    BodySpec b;
    b.name             = "block";
    b.material         = "clay";
    b.shape            = "rectangle";
    b.outline          = {{{0.0, 0.0}}, {{1.2, 0.0}}, {{1.2, 0.5}}, {{0.0, 0.5}}};
    b.initial_velocity = {{"2*y*y", "0"}};
    s.bodies           = {b};
    s.output.progress_interval = 0;
    return s;
  }
} // namespace

// A tiny scene: the memory per point grows by N_t floats + a double only
// with a windowed rate law (a double with the exponential average, nothing
// for softening or a depth profile); the CFL step is unchanged; the rate
// history survives the sorts and permutations.
TEST(StrengthSolver, MemoryOnlyForRateLawsAndHistoryFollowsPoints)
{
  const StrengthLaw constant;
  StrengthLaw       window = rate_law(RateLaw::log, 200);
  StrengthLaw       expo   = window;
  expo.averaging           = RateAveraging::exponential;
  StrengthLaw soft;
  soft.remoulded_ratio = 0.3;
  soft.xi95            = 0.2;
  StrengthLaw depth;
  depth.gradient = 500;
  depth.datum    = 0.5;

  MpmSolver base(shear_block(constant));
  base.initialise();
  const double b0 = base.bytes_per_point(), dt0 = base.stable_time_step();
  EXPECT_TRUE(base.points().rate_state.empty());
  EXPECT_TRUE(base.points().rate_buffer.empty());
  EXPECT_TRUE(base.point_strengths().empty());
  struct Case
  {
    const StrengthLaw *law;
    double             extra;
  };
  for (const auto &c : {Case{&window, 200 * 4. + 8.}, Case{&expo, 8.}, Case{&soft, 0.},
                        Case{&depth, 0.}})
    {
      MpmSolver s(shear_block(*c.law));
      s.initialise();
      EXPECT_NEAR(s.bytes_per_point() - b0, c.extra, 1e-9);
      EXPECT_EQ(s.stable_time_step(), dt0);
      EXPECT_EQ(s.point_strengths().size(), s.points().size());
    }

  MpmSolver s(shear_block(window));
  s.initialise();
  for (int k = 0; k < 25; ++k) // one sort at step 20
    s.advance();
  // scramble the store as a sort would, then step on
  auto &                     P = s.points();
  std::vector<std::uint32_t> rev(P.size());
  for (std::size_t i = 0; i < P.size(); ++i)
    rev[i] = static_cast<std::uint32_t>(P.size() - 1 - i);
  std::vector<double> scratch;
  P.permute(rev, scratch);
  for (int k = 0; k < 20; ++k) // another sort at step 40
    s.advance();
  EXPECT_EQ(s.rate_clock(0).k, 45u);
  const auto su  = s.point_strengths();
  double     max = 0;
  for (std::size_t p = 0; p < P.size(); ++p)
    {
      double sum = 0;
      for (unsigned j = 0; j < P.rate_slots; ++j)
        sum += P.rate_buffer[j * P.size() + p];
      ASSERT_NEAR(P.rate_state[p], sum, 1e-6 * sum + 1e-300) << "point " << P.id[p];
      EXPECT_GE(su[p], 1000.);
      max = std::max(max, su[p]);
    }
  // The flow v_x = 2 y^2 shears at 4 y; the top row of points (y = 0.475)
  // at 1.9 /s has s_u = 1000 (1 + 0.2 log10(1.9 / 3e-6)) = 2160 Pa (2148
  // measured after 45 steps, 0.03 s, in which the flow decelerates a
  // little). 30 Pa is a factor 1.4 on the rate: the solver's rate path
  // taking gamma_dot with a factor 2 or sqrt(3) (48-60 Pa) fails.
  EXPECT_NEAR(max, 1000. * (1 + 0.2 * std::log10(1.9 / 3e-6)), 30.);
}
