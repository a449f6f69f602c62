// Checkpoint and restart (source/mpm/checkpoint.cc): a run stopped and
// continued from its checkpoint is the uninterrupted run to the last bit.

#include <geompm/base/scene_reader.h>
#include <geompm/mpm/mpm_solver.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>

#include <sys/wait.h>

using namespace geompm;

namespace
{
  std::string read_file(const std::string &name)
  {
    std::ifstream      f(name, std::ios::binary);
    std::ostringstream s;
    s << f.rdbuf();
    return s.str();
  }

  /// A block fed through the left face and leaving through the free right
  /// one (inflow, outflow, retired points), geostatic, on two threads.
  Scene fed_block()
  {
    Scene s;
    s.name           = "unit";
    s.grid.origin    = {{0, 0}};
    s.grid.n_cells   = {{10, 6}};
    s.grid.cell_size = 0.1;
    s.grid.boundary  = {{BoundaryType::free, BoundaryType::free, BoundaryType::fixed,
                         BoundaryType::free}};
    s.time.end_time  = 0.8;
    s.time.cfl       = 0.4;
    s.mpm.threads    = 2;
    MaterialSpec m;
    m.name           = "clay";
    m.type           = MaterialType::von_mises;
    m.density        = 1000;
    m.poisson_ratio  = 0.3;
    m.shear_modulus  = 4e5;
    m.shear_strength = 500;
    s.materials      = {m};
    BodySpec b;
    b.name             = "slide";
    b.material         = "clay";
    b.shape            = "rectangle";
    b.outline          = {{{0.0, 0.0}}, {{0.4, 0.0}}, {{0.4, 0.2}}, {{0.0, 0.2}}};
    b.initial_velocity = {{"1", "0"}};
    b.inflow_velocity  = 1.0;
    b.inflow_base      = 0.0;
    b.inflow_thickness = 0.2;
    s.bodies           = {b};
    s.gravity          = {{0, -10}};
    s.geostatic.enabled       = true;
    s.geostatic.unit_weight   = 1e4;
    s.geostatic.surface_level = 0.2;
    s.output.progress_interval = 0;
    return s;
  }

  template <class T>
  void expect_same(const std::vector<T> &a, const std::vector<T> &b, const char *what)
  {
    ASSERT_EQ(a.size(), b.size()) << what;
    for (std::size_t i = 0; i < a.size(); ++i)
      ASSERT_EQ(a[i], b[i]) << what << " of point " << i; // bitwise: no tolerance
  }

  int run_cli(const std::string &args, const std::string &log)
  {
    const std::string cmd = std::string(GEOMPM_BINARY) + " " + args + " > " + log + " 2>&1";
    const int         status = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(status));
    return WEXITSTATUS(status);
  }
} // namespace

// State level: run 0.8 s at once, or to 0.65 s (after the front has reached
// the free face at 0.6 s, so points are being fed and deleted), checkpoint,
// and go on from the file in a new solver: every point array, the time and
// the mass and energy counters are the same bit for bit.
TEST(Checkpoint, RestoredRunEqualsTheUninterruptedOneBitForBit)
{
  const Scene s    = fed_block();
  const auto  file = ::testing::TempDir() + "geompm_checkpoint_state.bin";

  MpmSolver whole(s);
  whole.initialise();
  while (whole.time() < s.time.end_time - 1e-12)
    whole.advance();

  unsigned long steps_before = 0;
  {
    MpmSolver first(s);
    first.initialise();
    while (first.time() < 0.65)
      first.advance();
    steps_before = first.steps();
    EXPECT_GT(first.totals().mass_out, 0) << "the checkpoint is to hold outflow";
    first.write_checkpoint(file);
  }
  MpmSolver rest(s);
  rest.initialise();
  rest.read_checkpoint(file);
  EXPECT_EQ(rest.steps(), steps_before);
  while (rest.time() < s.time.end_time - 1e-12)
    rest.advance();

  EXPECT_EQ(rest.steps(), whole.steps());
  EXPECT_EQ(rest.time(), whole.time());
  const auto &A = whole.points(), &B = rest.points();
  expect_same(A.id, B.id, "id");
  for (const auto &[a, b, what] :
       {std::tuple{&A.x, &B.x, "x"}, {&A.y, &B.y, "y"}, {&A.vx, &B.vx, "vx"},
        {&A.vy, &B.vy, "vy"}, {&A.mass, &B.mass, "mass"}, {&A.volume, &B.volume, "volume"},
        {&A.f00, &B.f00, "F00"}, {&A.f11, &B.f11, "F11"}, {&A.sxx, &B.sxx, "sxx"},
        {&A.syy, &B.syy, "syy"}, {&A.sxy, &B.sxy, "sxy"}, {&A.szz, &B.szz, "szz"},
        {&A.xi, &B.xi, "xi"}})
    expect_same(*a, *b, what);
  const auto ta = whole.totals(), tb = rest.totals();
  EXPECT_GT(ta.mass_out, 0);
  EXPECT_EQ(ta.mass_in, tb.mass_in);
  EXPECT_EQ(ta.mass_out, tb.mass_out);
  EXPECT_EQ(ta.plastic_work, tb.plastic_work);
  EXPECT_EQ(ta.gravity_work, tb.gravity_work);
  EXPECT_EQ(ta.boundary_dissipation, tb.boundary_dissipation);
  EXPECT_EQ(ta.balance_error, tb.balance_error);
  std::filesystem::remove(file);
}

// The executable: the rate-dependent, softening T-bar at D/10 (rigid bar,
// contact, surcharge, window rate history, volumetric averaging), on two
// threads, stopped at Time/Maximum steps with a checkpoint and continued
// with --restart (and another MPM/Maximum speed), writes the same series.csv
// and points_final.csv as the run at once; a restart with another parameter
// is refused naming it, and one without a checkpoint says what it needs.
TEST(Checkpoint, RestartOfTheExecutableWritesTheSameSeriesAndPoints)
{
  const std::string prm = std::string(GEOMPM_SOURCE_DIR) + "/prm/tbar_rate.prm";
  const std::string dir = ::testing::TempDir() + "geompm_restart";
  std::filesystem::remove_all(dir);
  const std::string common =
    prm + " -s 'Grid/Number of cells=50, 72' -s 'Grid/Cell size=0.004'"
          " -s 'Materials/clay/Rate parameter mu=0.2'"
          " -s 'Materials/clay/Remoulded strength ratio=0.5'"
          " -s 'Materials/clay/Softening ductility xi95=2'"
          " -s 'Time/End time=0.2' -s 'Output/Series interval=0.01'"
          " -s 'Output/Write final points=true' -s 'MPM/Threads=2' -s 'Output/Progress interval=0'";
  ASSERT_EQ(run_cli(common + " -o " + dir + "/whole", dir + "_whole.log"), 0)
    << read_file(dir + "_whole.log");
  ASSERT_EQ(run_cli(common + " -o " + dir + "/parts -s 'Time/Maximum steps=300'"
                             " -s 'Output/Checkpoint interval=1e9'",
                    dir + "_first.log"),
            0)
    << read_file(dir + "_first.log");
  EXPECT_TRUE(std::filesystem::exists(dir + "/parts/checkpoint.bin"));

  // another strength: refused, naming the entry (exit status 2, input error)
  EXPECT_EQ(run_cli(common + " -o " + dir + "/parts --restart"
                             " -s 'Materials/clay/Rate parameter mu=0.1'",
                    dir + "_wrong.log"),
            2);
  const std::string wrong = read_file(dir + "_wrong.log");
  EXPECT_NE(wrong.find("Rate parameter mu = 0.1"), std::string::npos) << wrong;
  EXPECT_NE(wrong.find("other parameters"), std::string::npos) << wrong;
  // no checkpoint in the folder
  EXPECT_EQ(run_cli(common + " -o " + dir + "/empty --restart", dir + "_empty.log"), 2);
  EXPECT_NE(read_file(dir + "_empty.log").find("cannot read the checkpoint"), std::string::npos)
    << read_file(dir + "_empty.log");

  // the stability guard (0.2 m/s in tbar_rate.prm) may be raised, so that a
  // run it stopped can be followed past the event, but not lowered: a lower
  // guard might have stopped the part already run
  EXPECT_EQ(run_cli(common + " -o " + dir + "/parts --restart -s 'MPM/Maximum speed=0.1'",
                    dir + "_lower.log"),
            2);
  EXPECT_NE(read_file(dir + "_lower.log").find("not lower it"), std::string::npos)
    << read_file(dir + "_lower.log");
  // a checkpoint written before an entry existed (here: the listing of the
  // checkpoint without Loads/Surcharge/Follower) goes on with that entry at
  // its default, to the same series; with the entry set it is refused
  {
    std::filesystem::copy(dir + "/parts", dir + "/older");
    std::string       bin    = read_file(dir + "/older/checkpoint.bin");
    const std::size_t at     = 8 + sizeof(std::uint32_t); // magic, format version
    std::uint64_t     length = 0;
    ASSERT_GT(bin.size(), at + sizeof(length));
    std::memcpy(&length, bin.data() + at, sizeof(length));
    std::string       listing = bin.substr(at + sizeof(length), length);
    const std::string entry   = "Loads/Surcharge/Follower = false\n";
    const auto        where   = listing.find(entry);
    ASSERT_NE(where, std::string::npos) << listing;
    listing.erase(where, entry.size());
    length = listing.size();
    bin    = bin.substr(0, at) + std::string(reinterpret_cast<const char *>(&length), sizeof(length)) +
          listing + bin.substr(at + sizeof(std::uint64_t) + entry.size() + listing.size());
    std::ofstream(dir + "/older/checkpoint.bin", std::ios::binary) << bin;
    EXPECT_EQ(run_cli(common + " -o " + dir + "/older --restart -s Loads/Surcharge/Follower=true",
                      dir + "_older_set.log"),
              2);
    EXPECT_NE(read_file(dir + "_older_set.log").find("no entry Loads/Surcharge/Follower"),
              std::string::npos)
      << read_file(dir + "_older_set.log");
    ASSERT_EQ(run_cli(common + " -o " + dir + "/older --restart", dir + "_older.log"), 0)
      << read_file(dir + "_older.log");
    EXPECT_NE(read_file(dir + "_older.log").find("predates the entry Loads/Surcharge/Follower"),
              std::string::npos)
      << read_file(dir + "_older.log");
    EXPECT_EQ(read_file(dir + "/whole/series.csv"), read_file(dir + "/older/series.csv"));
  }
  // raised: here it does not fire in either part
  ASSERT_EQ(run_cli(common + " -o " + dir + "/parts --restart -s 'MPM/Maximum speed=5'",
                    dir + "_rest.log"),
            0)
    << read_file(dir + "_rest.log");
  EXPECT_NE(read_file(dir + "_rest.log").find("restart 1 from"), std::string::npos);
  const std::string series = read_file(dir + "/whole/series.csv");
  EXPECT_GT(std::count(series.begin(), series.end(), '\n'), 20);
  EXPECT_EQ(series, read_file(dir + "/parts/series.csv"));
  const std::string points = read_file(dir + "/whole/points_final.csv");
  EXPECT_GT(points.size(), 100000u);
  EXPECT_TRUE(points == read_file(dir + "/parts/points_final.csv"))
    << "points_final.csv differs after the restart";
  const std::string summary = read_file(dir + "/parts/summary.json");
  EXPECT_NE(summary.find("\"restarts\": 1"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"status\": \"completed\""), std::string::npos) << summary;
  EXPECT_FALSE(std::filesystem::exists(dir + "/parts/checkpoint.bin"))
    << "a run that reached its end keeps no checkpoint";
  std::filesystem::remove_all(dir);
}
