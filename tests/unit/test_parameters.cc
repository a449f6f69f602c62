#include <geompm/base/scene_reader.h>

#include <gtest/gtest.h>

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

  std::string write(const std::string &name, const std::string &text)
  {
    const std::string path = ::testing::TempDir() + name;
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
  const std::string bad = write("cli_bad.prm", replace(valid, "set Cell size = 0.1", "set Cell size = x"));
  const std::string out = ::testing::TempDir() + "cli_out";
  const std::string cmd = std::string(GEOMPM_BINARY) + " " + bad + " -o " + out + " 2> " + out + ".err";
  const int status = std::system(cmd.c_str());
  EXPECT_NE(status, 0);
  std::ifstream err(out + ".err");
  std::string   text((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Cell size"), std::string::npos) << text;
  EXPECT_EQ(std::system((std::string(GEOMPM_BINARY) + " /no/such.prm 2>/dev/null").c_str()) == 0, false);
}

// A run that goes unstable stops with status 3, names the step, and keeps
// its output up to then (summary.json with status "unstable").
TEST(Instability, RunStopsCleanlyAndKeepsOutput)
{
  const std::string file = write("cli_unstable.prm", valid);
  const std::string out  = ::testing::TempDir() + "unstable_out";
  const std::string cmd  = std::string(GEOMPM_BINARY) + " " + file + " -o " + out +
                          " -s \"Time/Fixed time step=0.01\" > /dev/null 2> " + out + ".err";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3);
  std::ifstream summary(out + "/summary.json");
  std::string   s((std::istreambuf_iterator<char>(summary)), std::istreambuf_iterator<char>());
  EXPECT_NE(s.find("\"status\": \"unstable\""), std::string::npos) << s;
  EXPECT_NE(s.find("step 0"), std::string::npos) << s;
  std::ifstream series(out + "/series.csv");
  EXPECT_TRUE(series.good());
}

TEST(BadInput, OverlappingBodies)
{
  std::string t = replace(valid, "set Names = soil\n", "set Names = soil, lump\n");
  t = replace(t, "    set Initial velocity = 0.1*x; 0\n  end\nend",
              "    set Initial velocity = 0.1*x; 0\n  end\n  subsection lump\n    set Material = clay\n"
              "    set Shape = circle\n    set Center = 0.5, 0.25\n    set Radius = 0.1\n  end\nend");
  const std::string out = ::testing::TempDir() + "overlap_out";
  const std::string f   = write("overlap.prm", t);
  const std::string cmd = std::string(GEOMPM_BINARY) + " " + f + " -o " + out + " > /dev/null 2> " + out + ".err";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::ifstream err(out + ".err");
  std::string   text((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Bodies/lump"), std::string::npos) << text;
  EXPECT_NE(text.find("overlaps body 'soil'"), std::string::npos) << text;
}
