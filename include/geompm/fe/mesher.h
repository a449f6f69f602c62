#pragma once
// Triangle meshes of the soil domain through gmsh's C++ API (SPEC 5,
// RITSS): the initial domain (a rectangle less a rigid body's region) and
// the re-meshing of a deformed domain from its boundary loops. Plain C++
// types only; gmsh stays inside mesher.cc.

#include <array>
#include <functional>
#include <vector>

namespace geompm
{
  /// Boundary ids of the soil's faces.
  namespace boundary_id
  {
    constexpr int left = 0, right = 1, bottom = 2, top = 3, structure = 4;
  } // namespace boundary_id

  /// Linear triangles (counter-clockwise) with their boundary edges.
  struct PlanarMesh
  {
    std::vector<std::array<double, 2>>   points;
    std::vector<std::array<unsigned, 3>> triangles;
    std::vector<std::array<unsigned, 2>> boundary_edges;
    std::vector<int>                     boundary_ids; ///< per boundary edge
  };

  /// A closed polyline: segment i joins points[i] and points[i + 1 mod n]
  /// and carries the boundary id segment_ids[i].
  struct BoundaryLoop
  {
    std::vector<std::array<double, 2>> points;
    std::vector<int>                   segment_ids;
  };

  /// Element size at (x, y).
  using SizeFunction = std::function<double(double, double)>;

  /// The rectangle xmin, ymin, xmax, ymax less the region of a rigid body
  /// (a disk of @p radius about @p center when @p outline is empty, else
  /// the polygon), meshed with the sizes of @p size. Boundary edges on the
  /// rectangle's faces get the ids left, right, bottom and top, the others
  /// (on the body) structure.
  PlanarMesh mesh_rectangle_less_body(const std::array<double, 4> &rectangle,
                                      const std::array<double, 2> &center, double radius,
                                      const std::vector<std::array<double, 2>> &outline,
                                      const SizeFunction &size);

  /// Meshes the domain bounded by @p loops (one outer loop and any holes),
  /// keeping every loop point as a mesh node and giving each new boundary
  /// edge the id of the segment it lies on.
  PlanarMesh mesh_loops(const std::vector<BoundaryLoop> &loops, const SizeFunction &size);

  /// The boundary loops of a mesh, from its boundary edges (each loop runs
  /// with the domain on its left).
  std::vector<BoundaryLoop> boundary_loops(const PlanarMesh &mesh);

  /// Drops the points of a loop that crowd closer than @p fraction x the
  /// local size, where both segments carry the same id and the boundary
  /// turns there by less than @p max_turn radians (corners and the ends
  /// of faces stay), so a re-mesh does not inherit boundary nodes that the
  /// flow has bunched together.
  BoundaryLoop coarsen_loop(const BoundaryLoop &loop, const SizeFunction &size,
                            double fraction = 0.6, double max_turn = 0.35);

  /// Quality 4 sqrt(3) A / (l1^2 + l2^2 + l3^2) of a triangle: 1 when
  /// equilateral, 0 when degenerate (negative when inverted).
  double triangle_quality(const std::array<double, 2> &a, const std::array<double, 2> &b,
                          const std::array<double, 2> &c);
} // namespace geompm
