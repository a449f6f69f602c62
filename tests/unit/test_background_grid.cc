#include <geompm/mpm/background_grid.h>

#include <gtest/gtest.h>

#include <set>

using namespace geompm;

// The structured node numbering of the hot loops and the deal.II grid agree:
// every FE_Q(1) DoF maps to one structured node, all nodes are covered, and
// the colorized boundary ids follow the Face order left, right, bottom, top.
TEST(BackgroundGrid, DealiiDofsMatchStructuredNodes)
{
  GridSpec g;
  g.origin    = {{-1.0, 2.0}};
  g.n_cells   = {{7, 4}};
  g.cell_size = 0.25;
  const BackgroundGrid grid(g);
  EXPECT_EQ(grid.n_cells(), 28u);
  EXPECT_EQ(grid.n_nodes(), 40u);
  const auto &map = grid.dof_to_node();
  ASSERT_EQ(map.size(), 40u);
  std::set<std::pair<unsigned, unsigned>> seen;
  for (const auto &ij : map)
    {
      EXPECT_LE(ij[0], 7u);
      EXPECT_LE(ij[1], 4u);
      seen.insert({ij[0], ij[1]});
    }
  EXPECT_EQ(seen.size(), 40u);
  const double x1 = -1.0 + 7 * 0.25, y1 = 2.0 + 4 * 0.25;
  EXPECT_EQ(grid.boundary_id_at(-1.0, 2.125), int(Face::left));
  EXPECT_EQ(grid.boundary_id_at(x1, 2.125), int(Face::right));
  EXPECT_EQ(grid.boundary_id_at(-0.875, 2.0), int(Face::bottom));
  EXPECT_EQ(grid.boundary_id_at(-0.875, y1), int(Face::top));
}
