#pragma once
// Dynamic FE mode for the run-out (SPEC 5, last item): plane-strain P2
// triangles on a gmsh mesh of the soil body's outline, small-strain
// increments on the current configuration (updated Lagrangian,
// Jaumann-rotated stress, von Mises radial return), implicit Newmark
// average acceleration (beta = 1/4, gamma = 1/2) with the consistent mass,
// Newton per step on K_t + 4M/dt^2, gravity, geostatic initial stress, and
// the seabed y = y_s as a rigid plane without separation (base nodes keep
// u_y fixed) carrying a regularised maximum shear tau_max tanh(v/v_reg).
// When an element's quality falls below FE/Minimum quality the deformed
// body is re-meshed from its boundary (gmsh, uniform size) and the state
// mapped (cell-mean Gauss-point state, P2 interpolation of u and v, a from
// M a = F); with FE/Remesh interval = 0 the run stops there instead.
// deal.II stays out of this header.

#include <geompm/base/scene.h>

#include <memory>
#include <string>

namespace geompm
{
  /// True for a scene that the dynamic run-out mode takes: one deformable
  /// body, gravity, and one rigid body at rest (velocity "0", "0") with
  /// the prescribed Contact normal (0, 1).
  bool is_dynamic_runout_scene(const Scene &scene);

  /// What a run ended with (for tests and the summary).
  struct DynamicRunoutResult
  {
    std::string status = "completed", message;
    unsigned    steps = 0, newton_iterations = 0, cuts = 0;
    double      time = 0;
    double      runout = 0;              ///< front toe displacement (max x of the soil)
    double      front_velocity_peak = 0; ///< of the series rows' finite difference
    double      front_velocity_peak_time = 0;
    double      stop_time = -1;          ///< -1: not at rest
    double      min_quality = 1;         ///< over the run
    double      kinetic_energy = 0;      ///< final, 1/2 v^T M v
    double      mean_velocity_x = 0;     ///< final, mass-weighted (momentum / mass)
    double      mean_displacement_x = 0; ///< final, mass-weighted
    double      max_speed = 0;           ///< final, largest nodal speed
    double      energy_balance_error = 0; ///< final, relative to the gravity work
  };

  class DynamicRunoutSolver
  {
  public:
    explicit DynamicRunoutSolver(const Scene &scene);
    ~DynamicRunoutSolver();
    /// Runs the scene; writes summary.json, series.csv, remeshes.csv,
    /// parameters.prm and fe_final.vtu. Returns the exit status (0 completed or at rest,
    /// 3 did not converge or the mesh degraded).
    int run();
    const DynamicRunoutResult &result() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
  };
} // namespace geompm
