#pragma once
// A gmsh PlanarMesh (fe/mesher.h) as a deal.II simplex triangulation. The
// FE solvers' sources include this; deal.II stays out of mesher.h.

#include <geompm/fe/mesher.h>

#include <deal.II/grid/tria.h>

#include <vector>

namespace geompm
{
  /// Replaces @p tria by the triangles of @p m, with the boundary ids of its
  /// boundary edges (the caller clears DoF handlers on @p tria first).
  inline void make_triangulation(const PlanarMesh &m, dealii::Triangulation<2> &tria)
  {
    std::vector<dealii::Point<2>>    vertices;
    std::vector<dealii::CellData<2>> cells(m.triangles.size());
    dealii::SubCellData              sub;
    for (const auto &p : m.points)
      vertices.emplace_back(p[0], p[1]);
    for (std::size_t c = 0; c < m.triangles.size(); ++c)
      cells[c].vertices = {m.triangles[c][0], m.triangles[c][1], m.triangles[c][2]};
    for (std::size_t e = 0; e < m.boundary_edges.size(); ++e)
      {
        dealii::CellData<1> line;
        line.vertices    = {m.boundary_edges[e][0], m.boundary_edges[e][1]};
        line.boundary_id = dealii::types::boundary_id(m.boundary_ids[e]);
        sub.boundary_lines.push_back(line);
      }
    tria.clear();
    tria.create_triangulation(vertices, cells, sub);
  }
} // namespace geompm
