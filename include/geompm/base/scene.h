#pragma once
// Plain description of a scene, filled from a parameter file by
// SceneReader (source/base/scene_reader.cc). No deal.II types here, so every
// subsystem can include it cheaply.

#include <geompm/material/strength.h>

#include <array>
#include <limits>
#include <cmath>
#include <string>
#include <vector>

namespace geompm
{
  /// Grid face order used everywhere: left, right, bottom, top.
  enum class Face : unsigned
  {
    left   = 0,
    right  = 1,
    bottom = 2,
    top    = 3
  };

  /// Grid boundary conditions (SPEC 1, step 4).
  enum class BoundaryType
  {
    fixed, ///< both velocity components zero
    slip,  ///< normal component zero (also a symmetry plane)
    free   ///< no constraint; points that cross it are deleted
  };

  enum class ShapeFunctionType
  {
    linear,
    gimp ///< uGIMP, l_p = h / (2 n_ppc)
  };

  /// Anti-locking volumetric averaging (theory 9.3): off, over the points
  /// of each background cell, or through the nodes (a point takes the
  /// shape-weighted mean of its nodes' volume-weighted means).
  enum class VolumetricAveraging
  {
    none,
    cell,
    nodal
  };

  enum class MaterialType
  {
    elastic,
    von_mises,
    rigid ///< carries no stress; its bodies move with a prescribed velocity
  };

  /// Tangential law of a Geo-contact pair (SPEC 3).
  enum class TangentialLaw
  {
    smooth,
    coulomb,
    maximum_shear
  };

  struct MaterialSpec
  {
    std::string  name;
    MaterialType type = MaterialType::elastic;
    double       density         = 0; ///< kg/m^3
    double       shear_modulus   = 0; ///< G, Pa
    double       poisson_ratio   = 0; ///< nu
    double       shear_strength  = 0; ///< s_u, Pa (von Mises); s_um of the strength law
    /// Depth profile, rate and softening of s_u (SPEC 4); its s_um is
    /// ignored (shear_strength is s_um): use strength_law().
    StrengthLaw strength;
    /// G(z) = shear_modulus * s_u0(z)/s_um (G/s_u constant with depth; K
    /// follows through nu), for a strength that grows with depth.
    bool modulus_follows_strength = false;

    /// The strength law with s_um = shear_strength.
    StrengthLaw strength_law() const
    {
      StrengthLaw l = strength;
      l.s_um        = shear_strength;
      return l;
    }

    double bulk_modulus() const
    {
      return 2. * shear_modulus * (1. + poisson_ratio) /
             (3. * (1. - 2. * poisson_ratio));
    }
    /// P-wave modulus K + 4G/3, for the CFL wave speed.
    double p_wave_modulus() const
    {
      return bulk_modulus() + 4. / 3. * shear_modulus;
    }
  };

  struct BodySpec
  {
    std::string name;
    std::string material;
    unsigned    material_index = 0;
    std::string shape; ///< rectangle | polygon | trapezoid | circle
    /// The outline as a polygon (rectangle, polygon, trapezoid), or empty
    /// for a circle.
    std::vector<std::array<double, 2>> outline;
    std::array<double, 2>              center = {{0, 0}};
    double                             radius = 0;
    /// half-circle: the kept half, "right" (x >= cx), "left", "top", "bottom"
    std::string half;
    bool        rigid = false;
    /// Rigid body velocity: two deal.II FunctionParser expressions in t.
    std::array<std::string, 2> velocity_function = {{"0", "0"}};
    /// Prescribed contact normal (out of the rigid body); zero = from the
    /// mass gradient.
    std::array<double, 2> contact_normal = {{0, 0}};
    /// Reaction normalisation N = F / (s_u L) * factor (s_u = 0: none).
    double normalising_strength = 0, normalising_length = 1, symmetry_factor = 1;
    /// Geostatic surface level of this body at x = 0 (NaN: Surface level)
    double geostatic_surface_level = std::numeric_limits<double>::quiet_NaN();
    /// Deformable bodies: unit direction of the front-toe probe (zero: none)
    std::array<double, 2> front_direction = {{0, 0}};
    bool has_front_probe() const
    {
      return !rigid && (front_direction[0] != 0 || front_direction[1] != 0);
    }
    /// Deformable bodies fed through the grid's left face (issue 7): the
    /// layer y in [inflow_base, inflow_base + inflow_thickness] enters at
    /// inflow_velocity (> 0, along +x; 0: no inflow); the grid nodes within
    /// inflow_zone cells of the face move at that velocity (the feeding
    /// boundary) and new columns of points are added at the face as the
    /// fed material advances.
    double inflow_velocity = 0, inflow_base = 0, inflow_thickness = 0, inflow_zone = 2;
    unsigned                           points_per_cell = 2;
    /// Two deal.II FunctionParser expressions in x, y.
    std::array<std::string, 2> initial_velocity = {{"0", "0"}};
    /// sxx, syy, sxy, szz (tension positive).
    std::array<double, 4> initial_stress = {{0, 0, 0, 0}};

    /// Bounding box xmin, ymin, xmax, ymax.
    std::array<double, 4> bounding_box() const;
    bool                  contains(double x, double y) const;
  };

  struct GridSpec
  {
    std::array<double, 2>       origin   = {{0, 0}};
    std::array<unsigned, 2>     n_cells  = {{1, 1}};
    double                      cell_size = 1;
    std::array<BoundaryType, 4> boundary = {{BoundaryType::slip,
                                             BoundaryType::slip,
                                             BoundaryType::slip,
                                             BoundaryType::slip}};
    double x_max() const { return origin[0] + n_cells[0] * cell_size; }
    double y_max() const { return origin[1] + n_cells[1] * cell_size; }
  };

  struct TimeSpec
  {
    double   end_time        = 1;
    double   cfl             = 0.5;
    unsigned max_steps       = 0;
    double   fixed_time_step = 0;
    bool     enforce_cfl     = true; ///< refuse a fixed dt above the CFL limit
    /// Stop detection: the run ends once every deformable point (or, with
    /// stop_on_fronts, every body's front toe) has moved slower than
    /// stop_speed for stop_duration (0: off)
    double   stop_speed      = 0;
    double   stop_duration   = 1;
    bool     stop_on_fronts  = false;
    /// Steady-flow stop (inflow scenes): the run ends once the outflow
    /// mass rate over the last steady_window seconds has stayed within
    /// steady_tolerance of the inflow rate for steady_hold seconds (0: off)
    double   steady_window    = 0;
    double   steady_tolerance = 0.05;
    double   steady_hold      = 0;
  };

  struct MpmSpec
  {
    ShapeFunctionType shape_functions      = ShapeFunctionType::gimp;
    double            flip_fraction        = 1;
    /// FLIP fraction of the points that carry a surcharge (point forces);
    /// negative: flip_fraction
    double            loaded_flip_fraction = -1;
    /// the non-FLIP share of the velocity update: 1 = PIC, m >= 2 =
    /// XPIC(m) (Hammerquist & Nairn 2017)
    unsigned          xpic_order           = 1;
    bool              musl                 = false; ///< MUSL instead of USL
    VolumetricAveraging volumetric_averaging = VolumetricAveraging::none; ///< anti-locking
    double            density_scaling      = 1;
    double            reference_velocity   = 0;
    unsigned          sort_interval        = 20;
    unsigned          threads              = 0;
    /// a grid velocity at a point above this stops the run as unstable
    /// [m/s] (0: no limit)
    double            maximum_speed        = 0;
    /// |energy balance error| above this at a series row stops the run as
    /// unstable (0: no limit)
    double            maximum_energy_error = 0;
  };

  /// The quasi-static FE solver (SPEC 5; `Solver = FE`).
  struct FeSpec
  {
    unsigned increments       = 50;   ///< load (displacement) increments over End time
    double   newton_tolerance = 1e-8; ///< |residual| / |internal force|
    unsigned max_iterations   = 25;   ///< Newton iterations per increment
    /// element size at the structure's edge (0: the grid's cell size
    /// everywhere); it grows by growth_ratio per element to the cell size
    double   fine_size    = 0;
    double   growth_ratio = 1.2;
    /// RITSS (a circle, wedge or polygon structure): the far-field element
    /// size (0: the cell size), re-meshing every remesh_interval
    /// increments or when an element's quality drops below
    /// minimum_quality, and the contact penalty per unit length as a
    /// multiple of G / fine_size
    double   coarse_size     = 0;
    unsigned remesh_interval = 10;
    double   minimum_quality = 0.3;
    double   contact_penalty = 10;
    /// state mapping at a re-mesh: the old cell's own linear field (true)
    /// or nodal recovery and interpolation (false)
    bool     cell_mapping = false;
    /// hold every node that has touched the structure in contact (FE only;
    /// the full-flow condition of the deep T-bar)
    bool     hold_contact = false;
    /// the rate's strain since the last remesh: the maximum shear of the
    /// accumulated strain tensor (true) or the sum of the increments'
    /// maximum shear strains (false)
    bool     tensor_rate = false;
    /// linear systems of the Newton steps: "UMFPACK" (deal.II's direct
    /// solver), "KLU" (Trilinos Amesos through deal.II's wrappers) or "AMG"
    /// (Trilinos ML preconditioned GMRES, for large systems)
    std::string linear_solver = "UMFPACK";
    double      krylov_tolerance = 1e-10; ///< AMG: GMRES residual / |rhs|
    /// dynamic run-out mode (Newmark): the fixed time step [s] and the
    /// slip velocity of the regularised interface tau = tau_max
    /// tanh(v_slip / v_reg) [m/s]
    double      dynamic_time_step   = 0.01;
    double      slip_regularisation = 0.01;
  };

  struct GeostaticSpec
  {
    bool                     enabled       = false;
    std::vector<std::string> bodies; ///< empty = all bodies
    double                   unit_weight   = 0;
    double                   k0            = 1;
    double                   surface_level = 0;
    /// inclination of the surface [degrees], rising to the right when
    /// positive; the surface passes through (0, surface_level)
    double                   surface_angle = 0;
  };

  struct SurchargeSpec
  {
    int    body     = -1; ///< index, -1 = none
    Face   face     = Face::top;
    double pressure = 0;
    /// true: a pressure normal to the loaded points' current polyline over
    /// its current length (a follower load, as the FE's); false: a fixed
    /// force p x initial spacing along the face's normal (dead load)
    bool follower = false;
    /// MPM: false: each loaded point carries its share of the load as a
    /// point force (Form = point forces); true: the nodal forces of the
    /// pressure on the surface of the points' GIMP domains, -p sum_p V_p
    /// grad Sbar_ip at the nodes around the loaded points (Form = consistent)
    bool consistent = false;
  };

  /// The s_u of a maximum-shear interface tau_max = alpha s_u.
  enum class InterfaceStrength
  {
    current,  ///< the soil's operative strength at the node (depth, rate, softening)
    initial,  ///< its initial strength s_u0(z) at the node (fixed)
    reference ///< s_u0(z) R(gamma_dot_ref): s_u,ref with Herschel-Bulkley (fixed)
  };

  /// The interface area A_i of a node for the maximum-shear force.
  enum class ShearArea
  {
    cell,         ///< A = h at the boundary nodes (SPEC 3)
    soil_cover,   ///< h min(1, m_s / (rho_s h^2 / 2)) at the boundary nodes
    mass_gradient ///< |grad m_r| / rho_r x the soil's cover, at every contact node
  };

  /// One Geo-contact pair: a deformable material against a rigid body.
  struct ContactPairSpec
  {
    std::string   name;
    unsigned      material   = 0; ///< the soil (deformable) material
    unsigned      rigid_body = 0; ///< index into Scene::bodies
    TangentialLaw law        = TangentialLaw::smooth;
    double        friction_coefficient = 0;  ///< Coulomb mu
    double        adhesion_factor      = 1;  ///< alpha: tau_max = alpha s_u
    double        maximum_shear_stress = 0;  ///< given tau_max (0: alpha s_u)
    InterfaceStrength interface_strength = InterfaceStrength::current;
    bool          penalty              = true;
    double        penalty_power        = 6;  ///< K
    /// f_p = 1 - (s'/h)^K (-> Bardenhagen as K -> infinity) instead of
    /// SPEC 3's (1 - s'/h)^K
    bool          penalty_complement   = false;
    ShearArea     shear_area           = ShearArea::cell;
    double        boundary_threshold   = 0.51;
    bool          no_separation        = false;
  };

  /// A named result: a statistic of a series.csv column, optionally over a
  /// window of another column's values.
  struct ResultSpec
  {
    std::string name, column, kind; ///< kind: mean | final | peak | min | std_over_mean
    std::string window_column;      ///< empty: all rows
    double      window_from = 0, window_to = 0;
    double      scale = 1;          ///< multiply the column by this first
    /// the published value or band [low, high] of this result (low = high
    /// for one value; both NaN: none), drawn by Solver = both
    double      reference_low = std::nan(""), reference_high = std::nan("");
  };

  struct OutputSpec
  {
    std::string directory;
    double      series_interval   = 0;
    double      snapshot_interval = 0;
    bool        write_grid        = false;
    bool        write_final_points = false;
    bool        snapshot_csv       = false; ///< points_NNNNN.csv with each snapshot
    double      progress_interval = 2;
    /// wall seconds between checkpoint.bin writes (0 = none; MPM only)
    double      checkpoint_interval = 0;
    /// continue from the output folder's checkpoint.bin (geompm --restart)
    bool        restart = false;
  };

  struct Scene
  {
    std::string                name   = "scene";
    std::string                solver = "MPM";
    std::string                parameter_file;
    GridSpec                   grid;
    TimeSpec                   time;
    MpmSpec                    mpm;
    FeSpec                     fe;
    std::array<double, 2>      gravity = {{0, 0}};
    GeostaticSpec              geostatic;
    SurchargeSpec              surcharge;
    std::vector<MaterialSpec>  materials;
    std::vector<BodySpec>      bodies;
    std::vector<ContactPairSpec> contacts;
    std::vector<ResultSpec>    results;
    OutputSpec                 output;
    /// The parameters as used (deal.II PRM text), written to the output.
    std::string                used_parameters;
  };
} // namespace geompm
