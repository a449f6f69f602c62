#pragma once
// RITSS large-deformation FE solver (SPEC 5, issue 5): plane-strain
// 6-node triangles on gmsh meshes, small-strain increments on the current
// configuration (updated Lagrangian, Jaumann-rotated stress), Newton per
// increment with the consistent von Mises tangent and the strength laws of
// SPEC 4 at the Gauss points, an analytical rigid surface (circle or
// polygon) driven by displacement with penalty node-to-surface contact,
// and remeshing with mapping of the Gauss-point state every N increments
// or when the element quality drops. deal.II stays out of this header.

#include <geompm/base/scene.h>

#include <memory>

namespace geompm
{
  class RitssSolver
  {
  public:
    explicit RitssSolver(const Scene &scene);
    ~RitssSolver();
    /// Runs the scene; writes summary.json, series.csv, remeshes.csv,
    /// parameters.prm and the final mesh (fe_final.vtu). Returns the exit
    /// status (0 completed, 3 did not converge).
    int run();

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
  };
} // namespace geompm
