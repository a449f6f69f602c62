#include <geompm/base/scene_reader.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <string>

using namespace geompm;

namespace
{
  const std::string valid = R"(
set Scene name = unit
subsection Grid
  set Origin = 0, 0
  set Number of cells = 20, 10
  set Cell size = 0.1
  set Left boundary = fixed
end
subsection Time
  set End time = 0.5
end
subsection Materials
  set Names = clay
  subsection clay
    set Type = von Mises
    set Density = 1600
    set Shear modulus = 167800
    set Poisson's ratio = 0.49
    set Undrained shear strength = 1000
  end
end
subsection Bodies
  set Names = soil
  subsection soil
    set Material = clay
    set Shape = rectangle
    set Rectangle = 0, 0, 1, 0.5
    set Initial velocity = 0.1*x; 0
  end
end
)";

  /// A scratch path of this test's own: ctest runs the discovered tests as
  /// separate processes side by side (-j2), so a shared name would race.
  std::string temp_path(const std::string &name)
  {
    const auto *info = ::testing::UnitTest::GetInstance()->current_test_info();
    return ::testing::TempDir() + "geompm_" + info->test_suite_name() + "_" + info->name() + "_" +
           name;
  }

  std::string write(const std::string &name, const std::string &text)
  {
    const std::string path = temp_path(name);
    std::ofstream(path) << text;
    return path;
  }

  /// The message of the InputError that reading @p text (+ overrides) throws.
  std::string error_of(const std::string &text, const std::vector<std::string> &o = {})
  {
    const std::string file = write("bad.prm", text);
    try
      {
        read_scene(file, o);
      }
    catch (const InputError &e)
      {
        return e.what();
      }
    return "";
  }

  std::string replace(std::string s, const std::string &from, const std::string &to)
  {
    const auto pos = s.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    return s.replace(pos, from.size(), to);
  }

  std::string read_file(const std::string &path)
  {
    std::ifstream f(path);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  }

  /// Run the executable on @p prm with output to temp_path(@p name) and the
  /// given extra arguments; returns the exit status and stderr.
  struct CliRun
  {
    int         exit_status;
    std::string stderr_text, output_dir;
  };
  CliRun run_cli(const std::string &prm, const std::string &name, const std::string &args = "")
  {
    const std::string out = temp_path(name);
    const std::string cmd = std::string(GEOMPM_BINARY) + " " + prm + " -o " + out + " " + args +
                            " > /dev/null 2> " + out + ".err";
    const int status = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(status));
    return {WEXITSTATUS(status), read_file(out + ".err"), out};
  }
} // namespace

TEST(Parameters, ParsesAValidScene)
{
  const Scene s = read_scene(write("ok.prm", valid));
  EXPECT_EQ(s.name, "unit");
  EXPECT_EQ(s.grid.n_cells[0], 20u);
  EXPECT_DOUBLE_EQ(s.grid.cell_size, 0.1);
  EXPECT_EQ(s.grid.boundary[0], BoundaryType::fixed);
  EXPECT_EQ(s.grid.boundary[1], BoundaryType::slip); // default
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].type, MaterialType::von_mises);
  EXPECT_DOUBLE_EQ(s.materials[0].shear_strength, 1000);
  ASSERT_EQ(s.bodies.size(), 1u);
  EXPECT_EQ(s.bodies[0].outline.size(), 4u);
  EXPECT_EQ(s.bodies[0].initial_velocity[0], "0.1*x");
  EXPECT_DOUBLE_EQ(s.output.series_interval, 0.5 / 200);
}

TEST(Parameters, OverridesReplaceEntries)
{
  const Scene s = read_scene(write("ok.prm", valid),
                             {"Grid/Cell size=0.05", "Materials/clay/Undrained shear strength=2000",
                              "Time/End time=2"});
  EXPECT_DOUBLE_EQ(s.grid.cell_size, 0.05);
  EXPECT_DOUBLE_EQ(s.materials[0].shear_strength, 2000);
  EXPECT_DOUBLE_EQ(s.time.end_time, 2);
}

TEST(Parameters, YoungsModulusGivesShearModulus)
{
  std::string t = replace(valid, "set Shear modulus = 167800", "set Young's modulus = 300");
  t             = replace(t, "set Poisson's ratio = 0.49", "set Poisson's ratio = 0.5e-0");
  EXPECT_NE(error_of(t).find("Poisson's ratio"), std::string::npos); // nu = 0.5 rejected
  t = replace(valid, "set Shear modulus = 167800", "set Young's modulus = 300");
  t = replace(t, "set Poisson's ratio = 0.49", "set Poisson's ratio = 0.25");
  const Scene s = read_scene(write("e.prm", t));
  EXPECT_DOUBLE_EQ(s.materials[0].shear_modulus, 120);
}

TEST(BadInput, MissingFile)
{
  try
    {
      read_scene("/nonexistent/scene.prm");
      FAIL();
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.prm"), std::string::npos);
    }
}

TEST(BadInput, UnknownEntryNamesFileLineAndEntry)
{
  const std::string msg = error_of(replace(valid, "set Cell size = 0.1", "set Cell sise = 0.1"));
  EXPECT_NE(msg.find("bad.prm"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Cell sise"), std::string::npos) << msg;
}

TEST(BadInput, WrongTypeNamesEntryAndPattern)
{
  const std::string msg = error_of(replace(valid, "set Cell size = 0.1", "set Cell size = small"));
  EXPECT_NE(msg.find("bad.prm"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Cell size"), std::string::npos) << msg;
  EXPECT_NE(msg.find("small"), std::string::npos) << msg;
}

TEST(BadInput, OutOfRangeValue)
{
  const std::string msg = error_of(replace(valid, "set Density = 1600", "set Density = -5"));
  EXPECT_NE(msg.find("Density"), std::string::npos) << msg;
}

TEST(BadInput, WrongSelection)
{
  const std::string msg =
    error_of(replace(valid, "set Left boundary = fixed", "set Left boundary = sticky"));
  EXPECT_NE(msg.find("Left boundary"), std::string::npos) << msg;
  EXPECT_NE(msg.find("fixed|slip|free"), std::string::npos) << msg;
}

TEST(BadInput, XpicWithInflowAndXpicOrderRange)
{
  // XPIC does not constrain an inflow zone's nodes: refused with inflow,
  // accepted without it; its order is 1 ... 8
  const std::vector<std::string> xpic = {"MPM/FLIP fraction=0.99", "MPM/XPIC order=2"};
  EXPECT_EQ(error_of(valid, xpic), "");
  auto with_inflow = xpic;
  with_inflow.push_back("Bodies/soil/Inflow velocity=1");
  with_inflow.push_back("Bodies/soil/Inflow layer=0, 0.5");
  const std::string msg = error_of(valid, with_inflow);
  EXPECT_NE(msg.find("MPM/XPIC order"), std::string::npos) << msg;
  EXPECT_NE(msg.find("inflow"), std::string::npos) << msg;
  EXPECT_NE(error_of(valid, {"MPM/XPIC order=0"}).find("XPIC order"), std::string::npos);
}

TEST(BadInput, StopOnFrontsNeedsAFrontProbe)
{
  // Stop measure = fronts watches the front toes: refused without a Front
  // direction, accepted with one
  const std::vector<std::string> fronts = {"Time/Stop speed=0.02", "Time/Stop measure=fronts"};
  const std::string msg = error_of(valid, fronts);
  EXPECT_NE(msg.find("Time/Stop measure"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Front direction"), std::string::npos) << msg;
  auto with_probe = fronts;
  with_probe.push_back("Bodies/soil/Front direction=1, 0");
  EXPECT_EQ(error_of(valid, with_probe), "");
  EXPECT_NE(error_of(valid, {"Time/Stop measure=front"}).find("Stop measure"), std::string::npos);
}

TEST(BadInput, UnknownMaterial)
{
  const std::string msg = error_of(replace(valid, "set Material = clay", "set Material = sand"));
  EXPECT_NE(msg.find("Bodies/soil/Material"), std::string::npos) << msg;
  EXPECT_NE(msg.find("sand"), std::string::npos) << msg;
}

TEST(BadInput, UnknownBodyInOverride)
{
  const std::string msg = error_of(valid, {"Bodies/pipe/Radius=1"});
  EXPECT_NE(msg.find("Bodies/pipe/Radius"), std::string::npos) << msg;
}

TEST(BadInput, BodyOutsideGrid)
{
  const std::string msg =
    error_of(replace(valid, "set Rectangle = 0, 0, 1, 0.5", "set Rectangle = 0, 0, 3, 0.5"));
  EXPECT_NE(msg.find("Bodies/soil/"), std::string::npos) << msg;
  EXPECT_NE(msg.find("outside the grid"), std::string::npos) << msg;
}

TEST(BadInput, ZeroSizeBody)
{
  const std::string msg =
    error_of(replace(valid, "set Rectangle = 0, 0, 1, 0.5", "set Rectangle = 0, 0, 0, 0.5"));
  EXPECT_NE(msg.find("Bodies/soil/Rectangle"), std::string::npos) << msg;
  EXPECT_NE(msg.find("zero"), std::string::npos) << msg;
}

TEST(BadInput, VonMisesWithoutStrength)
{
  const std::string msg = error_of(
    replace(valid, "set Undrained shear strength = 1000", "set Undrained shear strength = 0"));
  EXPECT_NE(msg.find("Materials/clay/Undrained shear strength"), std::string::npos) << msg;
}

TEST(BadInput, BadVelocityExpression)
{
  const std::string msg =
    error_of(replace(valid, "set Initial velocity = 0.1*x; 0", "set Initial velocity = 0.1*q; 0"));
  EXPECT_NE(msg.find("Initial velocity"), std::string::npos) << msg;
}

// The executable stops before any work, with a message and a non-zero status.
TEST(BadInput, ExecutableExitsNonZero)
{
  const auto run =
    run_cli(write("cli_bad.prm", replace(valid, "set Cell size = 0.1", "set Cell size = x")), "cli_out");
  EXPECT_NE(run.exit_status, 0);
  EXPECT_NE(run.stderr_text.find("Cell size"), std::string::npos) << run.stderr_text;
  EXPECT_NE(run_cli("/no/such.prm", "cli_missing").exit_status, 0);
}

// A run that goes unstable stops with status 3, names the step, and keeps
// its output up to then (summary.json with status "unstable").
TEST(Instability, RunStopsCleanlyAndKeepsOutput)
{
  const auto run = run_cli(write("cli_unstable.prm", valid), "unstable_out",
                           "-s \"Time/Fixed time step=0.01\"");
  EXPECT_EQ(run.exit_status, 3);
  const std::string s = read_file(run.output_dir + "/summary.json");
  EXPECT_NE(s.find("\"status\": \"unstable\""), std::string::npos) << s;
  EXPECT_NE(s.find("step 0"), std::string::npos) << s;
  std::ifstream series(run.output_dir + "/series.csv");
  EXPECT_TRUE(series.good());
}

TEST(BadInput, OverlappingBodies)
{
  std::string t = replace(valid, "set Names = soil\n", "set Names = soil, lump\n");
  t = replace(t, "    set Initial velocity = 0.1*x; 0\n  end\nend",
              "    set Initial velocity = 0.1*x; 0\n  end\n  subsection lump\n    set Material = clay\n"
              "    set Shape = circle\n    set Center = 0.5, 0.25\n    set Radius = 0.1\n  end\nend");
  const auto run = run_cli(write("overlap.prm", t), "overlap_out");
  EXPECT_EQ(run.exit_status, 2);
  EXPECT_NE(run.stderr_text.find("Bodies/lump"), std::string::npos) << run.stderr_text;
  EXPECT_NE(run.stderr_text.find("overlaps body 'soil'"), std::string::npos) << run.stderr_text;
}

// Strength laws (SPEC 4): the entries are read into the material, and bad
// values name the file and the entry.
TEST(Parameters, StrengthLawEntries)
{
  const std::string t = replace(valid, "set Undrained shear strength = 1000",
                                "set Undrained shear strength = 1000\n"
                                "    set Strength gradient = 1200\n"
                                "    set Strength datum = 0.5\n"
                                "    set Rate law = Herschel-Bulkley\n"
                                "    set Rate exponent beta = 0.3\n"
                                "    set Rate coefficient eta = 0.5\n"
                                "    set Reference strain rate = 3e-6\n"
                                "    set Remoulded strength ratio = 0.2\n"
                                "    set Softening ductility xi95 = 10\n"
                                "    set Rate window steps = 50\n"
                                "    set Rate averaging = exponential");
  const Scene s = read_scene(write("strength.prm", t));
  const auto  l = s.materials[0].strength_law();
  EXPECT_DOUBLE_EQ(l.s_um, 1000);
  EXPECT_DOUBLE_EQ(l.gradient, 1200);
  EXPECT_DOUBLE_EQ(l.datum, 0.5);
  EXPECT_EQ(l.rate_law, RateLaw::herschel_bulkley);
  EXPECT_DOUBLE_EQ(l.beta, 0.3);
  EXPECT_DOUBLE_EQ(l.eta, 0.5);
  EXPECT_DOUBLE_EQ(l.reference_rate, 3e-6);
  EXPECT_DOUBLE_EQ(l.remoulded_ratio, 0.2);
  EXPECT_DOUBLE_EQ(l.xi95, 10);
  EXPECT_EQ(l.window_steps, 50u);
  EXPECT_EQ(l.averaging, RateAveraging::exponential);
  // defaults: constant strength
  const auto d = read_scene(write("ok.prm", valid)).materials[0].strength_law();
  EXPECT_TRUE(d.is_uniform_constant());
  EXPECT_EQ(d.window_steps, 200u);
  EXPECT_EQ(d.averaging, RateAveraging::window);
  EXPECT_FALSE(std::isfinite(d.xi95));
  // xi95 = inf by override
  const auto o = read_scene(write("strength.prm", t), {"Materials/clay/Softening ductility xi95=inf"});
  EXPECT_FALSE(o.materials[0].strength_law().needs_softening());
}

TEST(BadInput, NegativeReferenceStrainRate)
{
  const std::string base = replace(valid, "set Undrained shear strength = 1000",
                                   "set Undrained shear strength = 1000\n    set Rate law = log");
  std::string msg = error_of(base, {"Materials/clay/Reference strain rate=-3e-6"});
  EXPECT_NE(msg.find("Reference strain rate"), std::string::npos) << msg;
  EXPECT_NE(msg.find("-3e-6"), std::string::npos) << msg;
  // a rate law without a reference rate (the default 0)
  msg = error_of(base);
  EXPECT_NE(msg.find("bad.prm"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Materials/clay/Reference strain rate"), std::string::npos) << msg;
  EXPECT_NE(msg.find("positive reference strain rate"), std::string::npos) << msg;
}

TEST(BadInput, RemouldedStrengthRatioOutOfRange)
{
  std::string msg = error_of(replace(valid, "set Undrained shear strength = 1000",
                                     "set Undrained shear strength = 1000\n"
                                     "    set Remoulded strength ratio = 1.5"));
  EXPECT_NE(msg.find("bad.prm"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Remoulded strength ratio"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1.5"), std::string::npos) << msg;
  msg = error_of(replace(valid, "set Undrained shear strength = 1000",
                         "set Undrained shear strength = 1000\n"
                         "    set Remoulded strength ratio = 0"));
  EXPECT_NE(msg.find("Materials/clay/Remoulded strength ratio"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(0, 1]"), std::string::npos) << msg;
}

TEST(BadInput, SofteningDuctilityNotANumber)
{
  for (const char *v : {"soft", "0", "-2"})
    {
      const std::string msg = error_of(valid, {std::string("Materials/clay/Softening ductility xi95=") + v});
      EXPECT_NE(msg.find("Materials/clay/Softening ductility xi95"), std::string::npos) << msg;
      EXPECT_NE(msg.find("inf for no softening"), std::string::npos) << msg;
    }
}

TEST(BadInput, SofteningLengthNeedsSofteningAndACellOrElement)
{
  const std::string soft = replace(valid, "set Undrained shear strength = 1000",
                                   "set Undrained shear strength = 1000\n"
                                   "    set Remoulded strength ratio = 0.2\n"
                                   "    set Softening ductility xi95 = 10");
  // accepted: l >= the cell size, with softening, MPM
  const Scene s = read_scene(write("nonlocal.prm", soft),
                             {"Materials/clay/Softening length=0.5",
                              "Materials/clay/Nonlocal weight=1.5"});
  EXPECT_TRUE(s.materials[0].strength_law().nonlocal_softening());
  EXPECT_DOUBLE_EQ(s.materials[0].strength_law().softening_length, 0.5);
  EXPECT_DOUBLE_EQ(s.materials[0].strength_law().nonlocal_weight, 1.5);
  // no softening to regularise
  std::string msg = error_of(valid, {"Materials/clay/Softening length=0.5"});
  EXPECT_NE(msg.find("Materials/clay/Softening length"), std::string::npos) << msg;
  EXPECT_NE(msg.find("needs softening"), std::string::npos) << msg;
  // shorter than a cell
  msg = error_of(soft, {"Materials/clay/Softening length=" +
                        std::to_string(0.5 * s.grid.cell_size)});
  EXPECT_NE(msg.find("at least the cell size"), std::string::npos) << msg;
  // the FE takes it at least as long as its finest element
  const Scene fe = read_scene(write("nonlocal_fe.prm", soft),
                              {"Materials/clay/Softening length=0.5", "Solver=FE",
                               "FE/Fine element size=0.25"});
  EXPECT_DOUBLE_EQ(fe.materials[0].strength_law().softening_length, 0.5);
  msg = error_of(soft, {"Materials/clay/Softening length=0.5", "Solver=both",
                        "FE/Fine element size=1"});
  EXPECT_NE(msg.find("at least the FE's finest element size"), std::string::npos) << msg;
  // m < 1 is out of the entry's range
  msg = error_of(soft, {"Materials/clay/Softening length=0.5", "Materials/clay/Nonlocal weight=0.5"});
  EXPECT_NE(msg.find("Nonlocal weight"), std::string::npos) << msg;
}

TEST(BadInput, StrengthLawOnElasticMaterial)
{
  const std::string msg =
    error_of(replace(valid, "set Type = von Mises", "set Type = elastic"),
             {"Materials/clay/Rate law=log", "Materials/clay/Reference strain rate=1e-5"});
  EXPECT_NE(msg.find("Materials/clay/Type"), std::string::npos) << msg;
}

// The executable rejects a bad strength entry with exit status 2.
TEST(BadInput, StrengthLawExitStatus)
{
  const auto run = run_cli(write("cli_strength.prm", valid), "cli_strength",
                           "-s \"Materials/clay/Remoulded strength ratio=0\"");
  EXPECT_EQ(run.exit_status, 2);
  EXPECT_NE(run.stderr_text.find("Remoulded strength ratio"), std::string::npos) << run.stderr_text;
}

TEST(BadInput, ModulusFollowingStrengthOnElasticMaterial)
{
  const std::string msg =
    error_of(replace(valid, "set Type = von Mises", "set Type = elastic"),
             {"Materials/clay/Shear modulus follows strength=true"});
  EXPECT_NE(msg.find("Materials/clay/Shear modulus follows strength"), std::string::npos) << msg;
  EXPECT_NE(msg.find("von Mises"), std::string::npos) << msg;
}

// A rigid body thinner than one cell lets soil through (the two faces' mass
// gradients cancel at the nodes inside it; theory 9.2): rectangles, bands
// and circles must be at least one cell thick, and exactly one cell is fine.
TEST(BadInput, RigidBodyThinnerThanACell)
{
  auto scene = [](const std::string &plate) {
    std::string t = replace(valid, "  set Names = clay\n", "  set Names = clay, steel\n");
    t = replace(t, "    set Undrained shear strength = 1000\n  end\nend",
                "    set Undrained shear strength = 1000\n  end\n  subsection steel\n"
                "    set Type = rigid\n    set Density = 7800\n  end\nend");
    t = replace(t, "set Names = soil\n", "set Names = soil, plate\n");
    t = replace(t, "    set Initial velocity = 0.1*x; 0\n  end\nend",
                "    set Initial velocity = 0.1*x; 0\n  end\n  subsection plate\n"
                "    set Material = steel\n    set Shape = rectangle\n    set Rectangle = " +
                  plate + "\n  end\nend\nsubsection Contact\n  set Pairs = c\n  subsection c\n"
                          "    set Soil material = clay\n    set Rigid body = plate\n  end\nend\n");
    return t;
  };
  const std::string msg = error_of(scene("0.2, 0.6, 1.8, 0.65"));
  EXPECT_NE(msg.find("Bodies/plate/Rectangle"), std::string::npos) << msg;
  EXPECT_NE(msg.find("thinner than the cell size"), std::string::npos) << msg;
  EXPECT_EQ(error_of(scene("0.2, 0.6, 1.8, 0.7")), "") << "one cell thick is enough";
}
