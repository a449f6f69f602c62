// The RITSS FE solver's geometry pieces (issue 5): the analytical rigid
// surfaces of the contact, gmsh meshes of the soil less a body and of
// boundary loops, and the 3-point rule of the P2 triangle.
#include <geompm/base/scene.h>
#include <geompm/fe/mesher.h>
#include <geompm/fe/return_mapping.h>
#include <geompm/fe/rigid_surface.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace geompm;

namespace
{
  double mesh_area(const PlanarMesh &m)
  {
    double a = 0;
    for (const auto &t : m.triangles)
      {
        const auto &p = m.points[t[0]], &q = m.points[t[1]], &r = m.points[t[2]];
        a += 0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (q[1] - p[1]));
      }
    return a;
  }
} // namespace

// A circle's gap is the distance to its rim, negative inside, with the
// radial normal; it follows the body's displacement.
TEST(FeRigidSurface, CircleGapAndNormal)
{
  BodySpec b;
  b.shape  = "half-circle";
  b.half   = "right";
  b.center = {{0, 1}};
  b.radius = 0.5;
  auto s   = RigidSurface::from_body(b);
  double n[2];
  EXPECT_NEAR(s.gap(0.8, 1, n), 0.3, 1e-14);
  EXPECT_NEAR(n[0], 1, 1e-14);
  EXPECT_NEAR(s.gap(0, 0.6, n), -0.1, 1e-14); // inside, below the centre
  EXPECT_NEAR(n[1], -1, 1e-14);
  s.set_displacement({{0, 0.5}});
  EXPECT_NEAR(s.gap(0, 0.6, n), 0.4, 1e-14); // the body moved up, away from it
  EXPECT_NEAR(n[1], -1, 1e-14);
}

// A half wedge on the symmetry plane x = 0: a point inside it next to the
// plane must find the slanted face, not the plane (which is no contact
// surface), and the apex region gives the normal towards the point.
TEST(FeRigidSurface, HalfWedgeIgnoresTheSymmetryPlane)
{
  BodySpec b;
  b.shape   = "wedge";
  b.outline = {{{0, 0}}, {{std::tan(M_PI / 6), 1}}, {{0, 1}}}; // 60 degree apex at the origin
  const auto s = RigidSurface::from_body(b, 0.0);
  double     n[2];
  const double g = s.gap(0.001, 0.5, n);
  EXPECT_LT(g, 0);
  EXPECT_GT(-g, 0.2); // far from the slanted face, though 0.001 from the plane
  EXPECT_NEAR(n[0], std::cos(M_PI / 6), 1e-12); // outward normal of the slanted face
  EXPECT_NEAR(n[1], -std::sin(M_PI / 6), 1e-12);
  EXPECT_NEAR(s.gap(0, -0.3, n), 0.3, 1e-12); // below the apex
  EXPECT_NEAR(n[1], -1, 1e-12);
}

// gmsh: the T-bar's soil (a rectangle less a half disk on its left face)
// has the right area, positive triangles, the sizes asked for near the
// bar, and its boundary ids on the right faces; its boundary is one loop
// that meshes again to the same area.
TEST(FeMesher, RectangleLessDiskAndRemeshOfItsLoop)
{
  const std::array<double, 4> rect = {{0, 0, 0.2, 0.28}};
  const double                R = 0.02, fine = 0.002;
  const SizeFunction size = [&](double x, double y) {
    const double d = std::max(0., std::hypot(x, y - 0.16) - R);
    return std::min(0.01, fine + 0.2 * d);
  };
  const PlanarMesh m = mesh_rectangle_less_body(rect, {{0, 0.16}}, R, {}, size);
  const double     exact = 0.2 * 0.28 - 0.5 * M_PI * R * R;
  EXPECT_NEAR(mesh_area(m), exact, 1e-3 * exact); // chords of the arc
  for (const auto &t : m.triangles)
    EXPECT_GT(triangle_quality(m.points[t[0]], m.points[t[1]], m.points[t[2]]), 0.3);
  unsigned on_bar = 0;
  for (std::size_t e = 0; e < m.boundary_edges.size(); ++e)
    {
      const auto &a = m.points[m.boundary_edges[e][0]], &b = m.points[m.boundary_edges[e][1]];
      const int   id = m.boundary_ids[e];
      if (id == boundary_id::structure)
        {
          ++on_bar;
          EXPECT_NEAR(std::hypot(a[0], a[1] - 0.16), R, 1e-9);
          EXPECT_LT(std::hypot(b[0] - a[0], b[1] - a[1]), 1.5 * fine);
        }
      else if (id == boundary_id::left)
        {
          EXPECT_TRUE(std::abs(a[0]) < 1e-12 && std::abs(b[0]) < 1e-12);
        }
      else if (id == boundary_id::top)
        {
          EXPECT_TRUE(std::abs(a[1] - 0.28) < 1e-12 && std::abs(b[1] - 0.28) < 1e-12);
        }
    }
  EXPECT_GT(on_bar, unsigned(M_PI * R / (1.5 * fine)));

  const auto loops = boundary_loops(m);
  ASSERT_EQ(loops.size(), 1u);
  const auto coarse = coarsen_loop(loops[0], size);
  EXPECT_LE(coarse.points.size(), loops[0].points.size());
  // the corners stay
  for (const auto &c : std::vector<std::array<double, 2>>{{{0.2, 0}}, {{0.2, 0.28}}, {{0, 0.28}}})
    {
      bool found = false;
      for (const auto &p : coarse.points)
        found = found || std::hypot(p[0] - c[0], p[1] - c[1]) < 1e-12;
      EXPECT_TRUE(found);
    }
  const PlanarMesh again = mesh_loops({coarse}, size);
  EXPECT_NEAR(mesh_area(again), mesh_area(m), 2e-3 * exact);
  for (const auto &t : again.triangles)
    EXPECT_GT(triangle_quality(again.points[t[0]], again.points[t[1]], again.points[t[2]]), 0.3);
  // every new boundary edge got the id of the segment it lies on
  for (std::size_t e = 0; e < again.boundary_edges.size(); ++e)
    if (again.boundary_ids[e] == boundary_id::right)
      {
        EXPECT_NEAR(again.points[again.boundary_edges[e][0]][0], 0.2, 1e-12);
      }
}

// The 3-point rule integrates quadratics exactly over the reference triangle.
TEST(FeQuadrature, ThreePointRuleIsExactForQuadratics)
{
  const auto q = three_point_rule();
  ASSERT_EQ(q.size(), 3u);
  double one = 0, xx = 0, xy = 0;
  for (unsigned i = 0; i < q.size(); ++i)
    {
      one += q.weight(i);
      xx += q.weight(i) * q.point(i)[0] * q.point(i)[0];
      xy += q.weight(i) * q.point(i)[0] * q.point(i)[1];
    }
  EXPECT_NEAR(one, 0.5, 1e-15);
  EXPECT_NEAR(xx, 1. / 12, 1e-15);
  EXPECT_NEAR(xy, 1. / 24, 1e-15);
}
