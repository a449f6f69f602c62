#include <geompm/fe/mesher.h>

#include <gmsh.h>

#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace geompm
{
  namespace
  {
    /// gmsh is initialised once per process and kept quiet.
    void start_gmsh()
    {
      static std::once_flag once;
      std::call_once(once, [] {
        gmsh::initialize();
        gmsh::option::setNumber("General.Terminal", 0);
        gmsh::option::setNumber("General.Verbosity", 1);
      });
    }

    /// Sizes from the callback only; Frontal-Delaunay triangles.
    void set_size_options(const SizeFunction &size)
    {
      gmsh::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 0);
      gmsh::option::setNumber("Mesh.MeshSizeFromPoints", 0);
      gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
      gmsh::option::setNumber("Mesh.Algorithm", 6);
      gmsh::option::setNumber("Mesh.ElementOrder", 1);
      gmsh::model::mesh::setSizeCallback(
        [size](int, int, double x, double y, double) { return size(x, y); });
    }

    /// Nodes and triangles of the current gmsh model; boundary edges with
    /// the curve they lie on.
    PlanarMesh read_mesh(std::vector<int> &edge_curves)
    {
      PlanarMesh               m;
      std::vector<std::size_t> tags;
      std::vector<double>      coord, param;
      gmsh::model::mesh::getNodes(tags, coord, param, -1, -1, false, false);
      std::unordered_map<std::size_t, unsigned> index;
      for (std::size_t i = 0; i < tags.size(); ++i)
        {
          index[tags[i]] = unsigned(m.points.size());
          m.points.push_back({{coord[3 * i], coord[3 * i + 1]}});
        }
      std::vector<std::size_t> element_tags, nodes;
      gmsh::model::mesh::getElementsByType(2, element_tags, nodes); // 3-node triangles
      for (std::size_t e = 0; 3 * e + 2 < nodes.size(); ++e)
        {
          std::array<unsigned, 3> t = {
            {index.at(nodes[3 * e]), index.at(nodes[3 * e + 1]), index.at(nodes[3 * e + 2])}};
          if (triangle_quality(m.points[t[0]], m.points[t[1]], m.points[t[2]]) < 0)
            std::swap(t[1], t[2]);
          m.triangles.push_back(t);
        }
      gmsh::vectorpair curves;
      gmsh::model::getEntities(curves, 1);
      for (const auto &c : curves)
        {
          std::vector<std::size_t> ltags, lnodes;
          gmsh::model::mesh::getElementsByType(1, ltags, lnodes, c.second);
          for (std::size_t e = 0; 2 * e + 1 < lnodes.size(); ++e)
            {
              m.boundary_edges.push_back({{index.at(lnodes[2 * e]), index.at(lnodes[2 * e + 1])}});
              edge_curves.push_back(c.second);
            }
        }
      if (m.triangles.empty())
        throw std::runtime_error("gmsh produced no triangles");
      return m;
    }
    /// Meshes the current model with @p size, reads it and removes the model.
    PlanarMesh generate_and_read(const SizeFunction &size, std::vector<int> &edge_curves)
    {
      set_size_options(size);
      gmsh::model::mesh::generate(2);
      PlanarMesh m = read_mesh(edge_curves);
      gmsh::model::mesh::removeSizeCallback();
      gmsh::model::remove();
      return m;
    }
  } // namespace

  double triangle_quality(const std::array<double, 2> &a, const std::array<double, 2> &b,
                          const std::array<double, 2> &c)
  {
    const double area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]));
    auto         l2   = [](const std::array<double, 2> &p, const std::array<double, 2> &q) {
      return (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]);
    };
    const double sum = l2(a, b) + l2(b, c) + l2(c, a);
    return sum > 0 ? 4 * std::sqrt(3.) * area / sum : 0;
  }

  PlanarMesh mesh_rectangle_less_body(const std::array<double, 4> &r,
                                      const std::array<double, 2> &center, const double radius,
                                      const std::vector<std::array<double, 2>> &outline,
                                      const SizeFunction &size)
  {
    start_gmsh();
    gmsh::model::add("soil");
    const int        rect = gmsh::model::occ::addRectangle(r[0], r[1], 0, r[2] - r[0], r[3] - r[1]);
    int              tool = -1;
    if (outline.empty())
      tool = gmsh::model::occ::addDisk(center[0], center[1], 0, radius, radius);
    else
      {
        std::vector<int> pts, lines;
        for (const auto &p : outline)
          pts.push_back(gmsh::model::occ::addPoint(p[0], p[1], 0));
        for (std::size_t i = 0; i < pts.size(); ++i)
          lines.push_back(gmsh::model::occ::addLine(pts[i], pts[(i + 1) % pts.size()]));
        tool = gmsh::model::occ::addPlaneSurface({gmsh::model::occ::addCurveLoop(lines)});
      }
    gmsh::vectorpair              out;
    std::vector<gmsh::vectorpair> map;
    gmsh::model::occ::cut({{2, rect}}, {{2, tool}}, out, map);
    gmsh::model::occ::synchronize();
    std::vector<int> curves;
    PlanarMesh       m = generate_and_read(size, curves);
    // ids by position: the rectangle's faces, else the body
    const double tol = 1e-9 * std::max(r[2] - r[0], r[3] - r[1]);
    for (const auto &e : m.boundary_edges)
      {
        const auto &a = m.points[e[0]], &b = m.points[e[1]];
        auto        on = [&](int c, double v) {
          return std::abs(a[c] - v) < tol && std::abs(b[c] - v) < tol;
        };
        m.boundary_ids.push_back(on(0, r[0]) ? boundary_id::left :
                                 on(0, r[2]) ? boundary_id::right :
                                 on(1, r[1]) ? boundary_id::bottom :
                                 on(1, r[3]) ? boundary_id::top :
                                               boundary_id::structure);
      }
    return m;
  }

  PlanarMesh mesh_loops(const std::vector<BoundaryLoop> &loops, const SizeFunction &size)
  {
    start_gmsh();
    gmsh::model::add("remesh");
    std::vector<int>   loop_tags;
    std::map<int, int> curve_id; // gmsh curve -> boundary id
    for (const auto &L : loops)
      {
        std::vector<int> pts, lines;
        for (const auto &p : L.points)
          pts.push_back(gmsh::model::geo::addPoint(p[0], p[1], 0));
        for (std::size_t i = 0; i < pts.size(); ++i)
          {
            const int c = gmsh::model::geo::addLine(pts[i], pts[(i + 1) % pts.size()]);
            curve_id[c] = L.segment_ids[i];
            lines.push_back(c);
          }
        loop_tags.push_back(gmsh::model::geo::addCurveLoop(lines));
      }
    gmsh::model::geo::addPlaneSurface(loop_tags);
    gmsh::model::geo::synchronize();
    std::vector<int> curves;
    PlanarMesh       m = generate_and_read(size, curves);
    for (const int c : curves)
      m.boundary_ids.push_back(curve_id.at(c));
    return m;
  }

  BoundaryLoop coarsen_loop(const BoundaryLoop &loop, const SizeFunction &size,
                            const double fraction, const double max_turn)
  {
    const std::size_t n = loop.points.size();
    if (n < 4)
      return loop;
    // keep: a point where the id changes or the boundary turns sharply
    std::vector<bool> fixed(n, false);
    for (std::size_t i = 0; i < n; ++i)
      {
        const std::size_t prev = (i + n - 1) % n, next = (i + 1) % n;
        const auto &      a = loop.points[prev], &b = loop.points[i], &c = loop.points[next];
        const double      t1 = std::atan2(b[1] - a[1], b[0] - a[0]);
        const double      t2 = std::atan2(c[1] - b[1], c[0] - b[0]);
        double            turn = std::abs(t2 - t1);
        if (turn > M_PI)
          turn = 2 * M_PI - turn;
        fixed[i] = loop.segment_ids[prev] != loop.segment_ids[i] || turn > max_turn;
      }
    // start at a kept point (or anywhere), walk, and drop a point while the
    // kept chord from the last kept point to the next one stays short
    std::size_t start = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (fixed[i])
        {
          start = i;
          break;
        }
    BoundaryLoop out;
    std::size_t  last = start;
    out.points.push_back(loop.points[start]);
    out.segment_ids.push_back(loop.segment_ids[start]);
    for (std::size_t k = 1; k < n; ++k)
      {
        const std::size_t i = (start + k) % n, next = (i + 1) % n;
        const auto &      p = loop.points[last], &q = loop.points[next];
        const double      chord = std::hypot(q[0] - p[0], q[1] - p[1]);
        const auto &      here  = loop.points[i];
        if (!fixed[i] && loop.segment_ids[i] == loop.segment_ids[last] &&
            chord < fraction * 2 * size(here[0], here[1]) && next != start)
          continue; // drop i: the chord from the last kept point to next is short
        out.points.push_back(here);
        out.segment_ids.push_back(loop.segment_ids[i]);
        last = i;
      }
    return out;
  }

  std::vector<BoundaryLoop> boundary_loops(const PlanarMesh &m)
  {
    // orient each boundary edge with the domain on its left (the
    // triangles are counter-clockwise: an edge a -> b of a triangle has it
    // on the left), then chain them
    std::map<std::pair<unsigned, unsigned>, bool> ccw; // (min, max) -> a < b runs ccw
    for (const auto &t : m.triangles)
      for (int k = 0; k < 3; ++k)
        {
          const unsigned a = t[k], b = t[(k + 1) % 3];
          ccw[{std::min(a, b), std::max(a, b)}] = a < b;
        }
    std::unordered_map<unsigned, std::pair<unsigned, int>> next; // start -> (end, id)
    for (std::size_t e = 0; e < m.boundary_edges.size(); ++e)
      {
        unsigned a = m.boundary_edges[e][0], b = m.boundary_edges[e][1];
        const auto it = ccw.find({std::min(a, b), std::max(a, b)});
        if (it == ccw.end())
          throw std::runtime_error("boundary edge not in any triangle");
        if ((a < b) != it->second)
          std::swap(a, b);
        next[a] = {b, m.boundary_ids[e]};
      }
    std::vector<BoundaryLoop> loops;
    while (!next.empty())
      {
        BoundaryLoop   L;
        const unsigned start = next.begin()->first;
        unsigned       v     = start;
        do
          {
            const auto it = next.find(v);
            if (it == next.end())
              throw std::runtime_error("open boundary loop");
            L.points.push_back(m.points[v]);
            L.segment_ids.push_back(it->second.second);
            const unsigned w = it->second.first;
            next.erase(it);
            v = w;
          }
        while (v != start);
        loops.push_back(std::move(L));
      }
    // the outer loop (largest area) first
    auto area = [](const BoundaryLoop &L) {
      double a = 0;
      for (std::size_t i = 0; i < L.points.size(); ++i)
        {
          const auto &p = L.points[i], &q = L.points[(i + 1) % L.points.size()];
          a += p[0] * q[1] - q[0] * p[1];
        }
      return 0.5 * a;
    };
    std::size_t outer = 0;
    for (std::size_t i = 1; i < loops.size(); ++i)
      if (area(loops[i]) > area(loops[outer]))
        outer = i;
    std::swap(loops[0], loops[outer]);
    return loops;
  }
} // namespace geompm
