#pragma once
// The MPM background grid: a deal.II Triangulation (structured rectangle of
// square cells, boundary ids 0..3 = left, right, bottom, top) whose FE_Q(1)
// DoF numbering gives the node numbering of the output. The hot loops use
// the equivalent structured index (i, j) directly: a point's cell is
// floor((x - x0)/h), no search. deal.II types stay in the .cc file.

#include <geompm/base/scene.h>

#include <memory>
#include <string>
#include <vector>

namespace geompm
{
  class BackgroundGrid
  {
  public:
    explicit BackgroundGrid(const GridSpec &spec);
    ~BackgroundGrid();

    const GridSpec &spec() const { return spec_; }
    unsigned        n_cells() const { return spec_.n_cells[0] * spec_.n_cells[1]; }
    /// (nx + 1)(ny + 1)
    unsigned n_nodes() const { return (spec_.n_cells[0] + 1) * (spec_.n_cells[1] + 1); }
    /// Structured node (i, j) of deal.II DoF d (FE_Q(1)).
    const std::vector<std::array<unsigned, 2>> &dof_to_node() const;
    /// Boundary id (0 left, 1 right, 2 bottom, 3 top) of the deal.II faces
    /// through the given point, or -1: for checks of the face convention.
    int boundary_id_at(double x, double y) const;

    /// Write the grid with nodal fields (one value per deal.II DoF, i.e.
    /// per structured node via dof_to_node()) through deal.II's DataOut.
    void write_vtu(const std::string &                     filename,
                   const std::vector<std::string> &        names,
                   const std::vector<std::vector<double>> &nodal_values) const;

  private:
    void build() const;

    GridSpec spec_;
    struct Impl;
    mutable std::unique_ptr<Impl>                 impl_;
    mutable std::vector<std::array<unsigned, 2>> dof_to_node_;
  };
} // namespace geompm
