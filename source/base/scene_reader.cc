#include <geompm/base/scene_reader.h>

#include <deal.II/base/function_parser.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/utilities.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace geompm
{
  using dealii::ParameterHandler;
  namespace Patterns = dealii::Patterns;

  namespace
  {
    /// deal.II's exception text carries a stack of internal details; the
    /// user needs its "Additional information" only.
    std::string user_part(const std::exception &e)
    {
      std::string       what = e.what();
      const std::string key  = "Additional information:";
      const auto        pos  = what.find(key);
      if (pos != std::string::npos)
        what = what.substr(pos + key.size());
      const auto stack = what.find("Stacktrace:");
      if (stack != std::string::npos)
        what = what.substr(0, stack);
      // collapse whitespace
      std::string out;
      bool        space = false;
      for (char c : what)
        {
          if (std::isspace(static_cast<unsigned char>(c)))
            space = !out.empty();
          else
            {
              if (space)
                out += ' ';
              out += c;
              space = false;
            }
        }
      while (!out.empty() && (out.back() == '-' || out.back() == ' '))
        out.pop_back();
      return out;
    }

    // ---------------------------------------------------------------- declare
    void declare_grid(ParameterHandler &prm)
    {
      prm.enter_subsection("Grid");
      prm.declare_entry("Origin", "0, 0", Patterns::List(Patterns::Double(), 2, 2),
                        "Lower-left corner of the background grid (x, y) [m].");
      prm.declare_entry("Number of cells", "10, 10",
                        Patterns::List(Patterns::Integer(1), 2, 2),
                        "Cells in x and y.");
      prm.declare_entry("Cell size", "1", Patterns::Double(0),
                        "Side h of the square cells [m].");
      for (const char *face : {"Left", "Right", "Bottom", "Top"})
        prm.declare_entry(std::string(face) + " boundary", "slip",
                          Patterns::Selection("fixed|slip|free"),
                          "fixed: both velocity components zero; slip: normal "
                          "component zero (symmetry plane); free: no "
                          "constraint, points crossing it are deleted.");
      prm.leave_subsection();
    }

    void declare_time(ParameterHandler &prm)
    {
      prm.enter_subsection("Time");
      prm.declare_entry("End time", "1", Patterns::Double(0), "Simulated time [s].");
      prm.declare_entry("CFL number", "0.5", Patterns::Double(0, 1),
                        "dt = CFL h / max_p(c_p + |v_p|).");
      prm.declare_entry("Maximum steps", "0", Patterns::Integer(0),
                        "Stop after this many steps (0 = no limit).");
      prm.declare_entry("Fixed time step", "0", Patterns::Double(0),
                        "Use this dt instead of the CFL step (0 = CFL step). "
                        "The run stops if it exceeds the CFL limit.");
      prm.declare_entry("Enforce CFL limit", "true", Patterns::Bool(),
                        "With a Fixed time step: stop before a step that exceeds the CFL "
                        "limit (false: take it anyway, for stability stress tests; the run "
                        "then stops when its state blows up, naming the step and point).");
      prm.declare_entry("Stop speed", "0", Patterns::Double(0),
                        "Stop detection [m/s]: the run ends once every deformable point "
                        "has moved slower than this (series.csv max_speed: the grid "
                        "velocity at the point, checked at the series rows) for Stop "
                        "duration; summary.json gets "
                        "results/stop_time, the start of that rest (0 = off).");
      prm.declare_entry("Stop duration", "1", Patterns::Double(0),
                        "Simulated time [s] the points must stay below Stop speed.");
      prm.declare_entry("Stop measure", "points", Patterns::Selection("points|fronts"),
                        "What must stay below Stop speed: points (every deformable "
                        "point) or fronts (the front toe of every body with a Front "
                        "direction, series.csv <body>_front_vel; for a slide whose "
                        "front has stopped while soil left behind still creeps near "
                        "Stop speed).");
      prm.declare_entry("Steady flow window", "0", Patterns::Double(0),
                        "Steady-flow stop for scenes with an inflow and a free face [s]: "
                        "the mass rates in and out are taken over the last this many "
                        "seconds of the series rows (series.csv mass_in, mass_out); the "
                        "run ends once they have agreed within Steady flow tolerance for "
                        "Steady flow hold seconds, and summary.json gets "
                        "results/steady_flow_time, when they began to agree (0 = off: run "
                        "to End time).");
      prm.declare_entry("Steady flow tolerance", "0.05", Patterns::Double(0),
                        "Steady-flow stop: largest |rate out - rate in| / rate in.");
      prm.declare_entry("Steady flow hold", "1", Patterns::Double(0),
                        "Steady-flow stop: simulated time [s] the rates must keep agreeing "
                        "(the window over which the steady results are averaged).");
      prm.leave_subsection();
    }

    void declare_mpm(ParameterHandler &prm)
    {
      prm.enter_subsection("MPM");
      prm.declare_entry("Shape functions", "GIMP", Patterns::Selection("GIMP|linear"),
                        "uGIMP with l_p = h/(2 n_ppc), or classic linear MPM.");
      prm.declare_entry("Update scheme", "USL", Patterns::Selection("USL|MUSL"),
                        "USL (SPEC 1): L and x from the updated nodal velocity v**; "
                        "MUSL (Sulsky 1995): L from the point velocities mapped back "
                        "to the grid (one more transfer, less small-mass noise).");
      prm.declare_entry("Volumetric averaging", "false", Patterns::Selection("false|true|cell|nodal"),
                        "Anti-locking for nearly incompressible soil: each point's mean "
                        "stress (before the force transfer) and volumetric strain rate "
                        "tr(L) are replaced by volume-weighted averages (B-bar-like). "
                        "true = cell: over the points of its background cell; nodal "
                        "(experimental): the shape-weighted mean of the averages at its "
                        "nodes, which also reaches a point alone in its cell but went "
                        "unstable on the smooth T-bar at D/20 (theory 9.3); false: off.");
      prm.declare_entry("FLIP fraction", "1", Patterns::Double(0, 1),
                        "Point velocity update: 1 = FLIP, 0 = PIC (or XPIC, see XPIC "
                        "order), between = blend.");
      prm.declare_entry("Loaded points FLIP fraction", "-1", Patterns::Double(-1, 1),
                        "FLIP fraction of the points that carry the surcharge "
                        "(Loads/Surcharge, the outermost row of points of the loaded "
                        "face); -1 = the FLIP fraction. A PIC share there damps the "
                        "grid-invisible velocity noise that builds up on a loaded free "
                        "surface (theory 8, 9.4).");
      prm.declare_entry("XPIC order", "1", Patterns::Integer(1, 8),
                        "The non-FLIP share of the velocity update (1 - FLIP fraction): "
                        "1 = PIC; m >= 2 = XPIC(m) of Hammerquist & Nairn (2017), which "
                        "removes the grid-invisible point-velocity noise as PIC does but "
                        "damps a resolved mode only by (1 - lambda)^m instead of "
                        "(1 - lambda) (lambda its grid round-trip factor); m - 1 more "
                        "grid round trips per step. No effect at FLIP fraction 1.");
      prm.declare_entry("Density scaling factor", "1", Patterns::Double(1),
                        "Mass scaling for quasi-static runs (1 = none). The "
                        "run reports the Johnson number it implies.");
      prm.declare_entry("Reference velocity", "0", Patterns::Double(0),
                        "Velocity for the Johnson number rho v^2/s_u "
                        "(0 = the largest driving speed of a rigid body, or without "
                        "one the largest initial point speed).");
      prm.declare_entry("Sort interval", "20", Patterns::Integer(1),
                        "Re-sort the points by cell every this many steps.");
      prm.declare_entry("Threads", "0", Patterns::Integer(0),
                        "Worker threads (0 = all cores).");
      prm.declare_entry("Maximum speed", "0", Patterns::Double(0),
                        "Stability guard [m/s]: a run in which the grid velocity at any "
                        "point (series.csv max_speed) exceeds this stops as unstable, "
                        "naming the step, the point and its speed, and keeps its last good "
                        "output (0 = no limit). For quasi-static penetration about 10 "
                        "times the structure's speed: the soil moves at most about twice "
                        "as fast as the bar, and a FLIP velocity noise that reaches the "
                        "grid shows as a jump (theory 8).");
      prm.declare_entry("Maximum energy error", "0", Patterns::Double(0),
                        "Stability guard: a run whose |energy balance error| (series.csv "
                        "energy_balance_error) exceeds this at a series row stops as "
                        "unstable, naming the step and the fastest point, and keeps its "
                        "last good output (0 = no limit). It catches an instability that "
                        "bursts and is damped again, which the run would otherwise "
                        "complete with the energy it created (stress_cfl: the run-out at "
                        "CFL 0.7 and 0.8).");
      prm.leave_subsection();
    }

    void declare_loads(ParameterHandler &prm)
    {
      prm.enter_subsection("FE");
      prm.declare_entry("Increments", "50", Patterns::Integer(1),
                        "Solver = FE: displacement increments over the End time.");
      prm.declare_entry("Newton tolerance", "1e-8", Patterns::Double(0),
                        "Solver = FE: Newton stops when |residual| <= tolerance x "
                        "|internal force|.");
      prm.declare_entry("Fine element size", "0", Patterns::Double(0),
                        "Solver = FE: element size at the structure's edge on the soil "
                        "surface (0 = Grid/Cell size everywhere); it grows by 'Growth "
                        "ratio' per element up to Grid/Cell size.");
      prm.declare_entry("Growth ratio", "1.2", Patterns::Double(1),
                        "Solver = FE: growth of the element size away from the "
                        "structure's edge.");
      prm.declare_entry("Maximum Newton iterations", "25", Patterns::Integer(1),
                        "Solver = FE: an increment that has not converged by then is "
                        "halved, down to 1/1024 of its size, before the run stops "
                        "(status unstable).");
      prm.declare_entry("Coarse element size", "0", Patterns::Double(0),
                        "Solver = FE with a circle, wedge or polygon structure: the largest "
                        "element size, far from the structure (0 = Grid/Cell size); in the "
                        "dynamic run-out mode the uniform element size.");
      prm.declare_entry("Remesh interval", "10", Patterns::Integer(0),
                        "Solver = FE (RITSS): re-mesh the deformed soil every this many "
                        "increments (0 = only on element quality). The dynamic run-out mode "
                        "re-meshes on element quality only, and not at all when this is 0.");
      prm.declare_entry("Minimum quality", "0.3", Patterns::Double(0, 1),
                        "Solver = FE (RITSS): re-mesh when an element's quality 4 sqrt(3) "
                        "A / sum l^2 falls below this (also in the dynamic run-out mode; "
                        "with Remesh interval = 0 that mode stops there).");
      prm.declare_entry("State mapping", "nodal", Patterns::Selection("cell|nodal"),
                        "Solver = FE (RITSS): at a re-mesh a new Gauss point takes the "
                        "linear field through the 3 Gauss points of the old cell around it "
                        "(cell), or the old state recovered at the vertices and "
                        "interpolated (nodal, smoother). Either is returned to the yield "
                        "surface where it overshoots.");
      prm.declare_entry("Rate measure", "increments", Patterns::Selection("increments|tensor"),
                        "Solver = FE (RITSS) with a rate law: the strain rate is the "
                        "maximum shear strain since the last remesh over its time, the "
                        "strain being the sum of the increments' maximum shear strains "
                        "(increments) or the maximum shear of the strain tensor accumulated "
                        "since the remesh (tensor, as a small-strain analysis between "
                        "remeshes sees it).");
      prm.declare_entry("Linear solver", "UMFPACK", Patterns::Selection("UMFPACK|KLU|AMG"),
                        "Solver = FE: the linear systems of the Newton steps by deal.II's "
                        "UMFPACK (direct, the fastest for 2D systems of some 10^4 DoFs), "
                        "Trilinos Amesos KLU (direct) or GMRES preconditioned by Trilinos ML "
                        "algebraic multigrid (for large systems), both through deal.II's "
                        "Trilinos wrappers.");
      prm.declare_entry("Krylov tolerance", "1e-10", Patterns::Double(0, 1),
                        "Solver = FE, Linear solver = AMG: GMRES stops at this residual "
                        "relative to the right-hand side.");
      prm.declare_entry("Hold contact", "false", Patterns::Bool(),
                        "Solver = FE (RITSS): a soil node that has touched the structure "
                        "stays in contact (full flow, as the limit analyses of a deep T-bar "
                        "assume); the MPM is not affected.");
      prm.declare_entry("Contact penalty", "10", Patterns::Double(0),
                        "Solver = FE (RITSS): normal and tangential contact penalty per "
                        "unit length, as a multiple of G / Fine element size.");
      prm.declare_entry("Dynamic time step", "0.01", Patterns::Double(0),
                        "Solver = FE, run-out scene (a soil body under gravity on a rigid "
                        "seabed with Contact normal = 0, 1): the fixed time step of the "
                        "implicit Newmark (average acceleration) dynamic mode [s].");
      prm.declare_entry("Slip regularisation velocity", "0.01", Patterns::Double(0),
                        "Solver = FE, run-out scene: the interface shear on the seabed is "
                        "tau_max tanh(v_slip / v_reg) with this v_reg [m/s] (a node under "
                        "a shear below tau_max creeps at v_reg atanh(tau / tau_max)).");
      prm.leave_subsection();

      prm.enter_subsection("Loads");
      prm.declare_entry("Gravity", "0, 0", Patterns::List(Patterns::Double(), 2, 2),
                        "Gravity vector [m/s^2]; rotate it to model a slope.");
      prm.enter_subsection("Geostatic");
      prm.declare_entry("Enabled", "false", Patterns::Bool(),
                        "Initial stress sigma_v = gamma' (surface - y), "
                        "sigma_h = sigma_zz = K0 sigma_v (compression).");
      prm.declare_entry("Bodies", "", Patterns::List(Patterns::Anything()),
                        "Bodies that get it (empty = every body).");
      prm.declare_entry("Unit weight", "0", Patterns::Double(0),
                        "Submerged unit weight gamma' [N/m^3].");
      prm.declare_entry("K0", "1", Patterns::Double(0), "Earth pressure coefficient.");
      prm.declare_entry("Surface level", "0", Patterns::Double(),
                        "y of the soil surface at x = 0 [m].");
      prm.declare_entry("Surface from bodies", "false", Patterns::Bool(),
                        "Each body's surface is the line at Surface angle through its "
                        "highest outline vertex, instead of Surface level (a block whose "
                        "size comes from other entries).");
      prm.declare_entry("Surface angle", "0", Patterns::Double(-89, 89),
                        "Inclination of the surface [degrees], rising to the right when "
                        "positive: sigma_n = gamma' d with d the depth normal to it, "
                        "sigma_t = sigma_zz = K0 sigma_n, rotated to x, y (a soil layer "
                        "parallel to a physical slope; give gamma' cos(angle)).");
      prm.leave_subsection();
      prm.enter_subsection("Surcharge");
      prm.declare_entry("Body", "", Patterns::Anything(),
                        "Body whose face carries the surcharge (empty = none).");
      prm.declare_entry("Face", "top", Patterns::Selection("top|bottom|left|right"),
                        "Side that is loaded: the outermost point of each point "
                        "column (top, bottom) or row (left, right) of the body.");
      prm.declare_entry("Pressure", "0", Patterns::Double(0),
                        "Surcharge pressure [Pa], pushing into the body.");
      prm.declare_entry("Follower", "false", Patterns::Bool(),
                        "MPM: true = a pressure normal to the current surface through "
                        "the loaded points, over its current length (a follower load, "
                        "as the FE's surcharge always is); false = a fixed force, "
                        "pressure x initial point spacing, along the face's normal "
                        "(a dead load, which on a surface that has tilted by theta "
                        "adds a shear traction of about p sin(theta) along it).");
      prm.declare_entry("Form", "point forces",
                        Patterns::Selection("point forces|consistent"),
                        "MPM: point forces = each loaded point carries its share of "
                        "the load as a point force, spread by its GIMP weights (see "
                        "Follower); consistent = the nodal forces of the pressure on the "
                        "current surface of the points' GIMP domains, -p sum_p V_p grad "
                        "S_ip at the nodes around the loaded points, which balance the "
                        "internal force of a stress -p node by node on any surface "
                        "shape (a follower load; point forces leave a spurious "
                        "deviatoric stress of up to ~0.15 p on a surface inclined to "
                        "the grid). Needs GIMP.");
      prm.leave_subsection();
      prm.leave_subsection();
    }

    void declare_material(ParameterHandler &prm, const std::string &name)
    {
      prm.enter_subsection(name);
      prm.declare_entry("Type", "elastic", Patterns::Selection("elastic|von Mises|rigid"),
                        "Linear elastic (Jaumann rate), von Mises "
                        "elastic-perfectly plastic (radial return), or rigid "
                        "(no stress; its bodies move with their velocity function).");
      prm.declare_entry("Density", "1000", Patterns::Double(0), "rho [kg/m^3].");
      prm.declare_entry("Young's modulus", "0", Patterns::Double(0),
                        "E [Pa]; give exactly one of E, G.");
      prm.declare_entry("Shear modulus", "0", Patterns::Double(0),
                        "G [Pa]; give exactly one of E, G.");
      prm.declare_entry("Shear modulus ratio", "0", Patterns::Double(0),
                        "G / s_u,ref instead of an absolute G or E (von Mises; s_u,ref = "
                        "Reference strength when given, else the Undrained shear strength).");
      prm.declare_entry("Reference strength", "0", Patterns::Double(0),
                        "s_u,ref [Pa]: the strength at the reference strain rate, instead of "
                        "the Undrained shear strength; with the Herschel-Bulkley law "
                        "s_um = s_u,ref / (1 + eta) (the strength at zero rate), otherwise "
                        "s_um = s_u,ref.");
      prm.declare_entry("Poisson's ratio", "0.3", Patterns::Double(0, 0.5),
                        "nu (below 0.5).");
      prm.declare_entry("Undrained shear strength", "0", Patterns::Double(0),
                        "s_u [Pa], yield sqrt(J2) = s_u (von Mises); with a strength "
                        "law (below) s_um, the strength at the datum and the reference "
                        "rate (log, power law) or at zero rate (Herschel-Bulkley, whose "
                        "strength at the reference rate is (1 + eta) s_um: give that as "
                        "Reference strength instead).");
      // Strength law (SPEC 4): s_u = (s_um + k z) R(gamma_dot) D(xi)
      prm.declare_entry("Strength gradient", "0", Patterns::Double(0),
                        "k [Pa/m]: s_u0 = s_um + k z with z = max(0, Strength datum - y0), "
                        "y0 the point's initial height.");
      prm.declare_entry("Strength datum", "0", Patterns::Double(),
                        "y [m] where z = 0 (usually the soil surface).");
      prm.declare_entry("Rate law", "none", Patterns::Selection("none|log|power|Herschel-Bulkley"),
                        "Rate factor R of the moving-average maximum shear strain rate g: "
                        "none: R = 1; log: R = 1 + mu log10(max(g, g_ref)/g_ref); power: "
                        "R = (max(g, g_ref)/g_ref)^beta; Herschel-Bulkley: R = 1 + eta "
                        "(g/g_ref)^beta (s_um then the strength at zero rate).");
      prm.declare_entry("Rate parameter mu", "0", Patterns::Double(0),
                        "mu of the log law (strength increase per decade of rate).");
      prm.declare_entry("Rate exponent beta", "0", Patterns::Double(0),
                        "beta of the power and Herschel-Bulkley laws.");
      prm.declare_entry("Rate coefficient eta", "0", Patterns::Double(0),
                        "eta of the Herschel-Bulkley law.");
      prm.declare_entry("Reference strain rate", "0", Patterns::Double(0),
                        "g_ref [1/s], > 0 with a rate law.");
      prm.declare_entry("Remoulded strength ratio", "1", Patterns::Double(0, 1),
                        "delta_rem = 1/S_t in (0, 1] of the softening factor D = delta_rem + "
                        "(1 - delta_rem) exp(-3 xi/xi95) (1 = no softening).");
      prm.declare_entry("Softening ductility xi95", "inf", Patterns::Anything(),
                        "xi95: the plastic shear strain for 95 % of the remoulding; a "
                        "positive number, or inf for no softening.");
      prm.declare_entry("Softening length", "0", Patterns::Double(0),
                        "l [m]: regularised (nonlocal) softening: xi accumulates the "
                        "Gaussian average, weights exp(-(r/l)^2) over the material's "
                        "points (MPM) or Gauss points (FE), of the plastic shear strain "
                        "increments, so that remoulded bands take a width set by l, not by "
                        "the cells or elements (at least the cell size, and the FE's Fine "
                        "element size; 0 = SPEC 4's local law).");
      prm.declare_entry("Nonlocal weight", "1", Patterns::Double(1),
                        "m >= 1 of the over-nonlocal form dxi = (1 - m) dxi_local + m "
                        "dxi_nonlocal (Vermeer & Brinkgreve 1994; 1 = the plain average); "
                        "with a Softening length only.");
      prm.declare_entry("Rate window steps", "200", Patterns::Integer(1),
                        "N_t: g is the average of the maximum shear strain increments of "
                        "the last N_t steps over their time (of all steps while fewer).");
      prm.declare_entry("Shear modulus follows strength", "false", Patterns::Bool(),
                        "true: G(z) = G s_u0(z)/s_um (G/s_u constant with depth, K through "
                        "nu); the time step uses the largest G of the material's points.");
      prm.declare_entry("Rate averaging", "window", Patterns::Selection("window|exponential"),
                        "window: the exact moving average (N_t floats per point); "
                        "exponential: g <- g + (g_k - g)/min(k, N_t) (one double per point).");
      prm.leave_subsection();
    }

    void declare_body(ParameterHandler &prm, const std::string &name)
    {
      prm.enter_subsection(name);
      prm.declare_entry("Material", "", Patterns::Anything(),
                        "Name of one of Materials/Names.");
      prm.declare_entry("Shape", "rectangle",
                        Patterns::Selection(
                          "rectangle|polygon|trapezoid|circle|half-circle|wedge|band"),
                        "Outline of the body.");
      prm.declare_entry("Rectangle", "0, 0, 1, 1", Patterns::List(Patterns::Double(), 4, 4),
                        "x0, y0, x1, y1 (rectangle).");
      prm.declare_entry("Center", "0, 0", Patterns::List(Patterns::Double(), 2, 2),
                        "Centre (circle, half-circle).");
      prm.declare_entry("Radius", "0", Patterns::Double(0), "Radius (circle, half-circle).");
      prm.declare_entry("Half", "right", Patterns::Selection("right|left|top|bottom"),
                        "The half of the circle that is kept (half-circle), or "
                        "the half of the wedge (wedge: left keeps the left half, any "
                        "other value the right; Full wedge keeps both).");
      prm.declare_entry("Wedge", "0, 0, 60, 1", Patterns::List(Patterns::Double(), 4, 4),
                        "apex x, apex y, apex angle [degrees], height: a wedge "
                        "pointing down from its top at apex y + height (wedge).");
      prm.declare_entry("Full wedge", "false", Patterns::Bool(),
                        "Both halves of the wedge (false: only the half named by Half).");
      prm.declare_entry("Band", "0, 0, 1, 0, 0.1", Patterns::List(Patterns::Double(), 5, 5),
                        "x0, y0, x1, y1, thickness: a band below the line from "
                        "(x0, y0) to (x1, y1) (to the right of the direction) (band).");
      prm.declare_entry("Vertices", "", Patterns::Anything(),
                        "Polygon vertices 'x0,y0; x1,y1; ...' (counter-clockwise or clockwise).");
      prm.declare_entry("Trapezoid area", "0", Patterns::Double(0),
                        "Cross-section area [m^2] of a symmetric trapezoid (both end faces "
                        "at the angle that gives it from the base and thickness; the angles "
                        "of Trapezoid are then ignored; 0 = use them).");
      prm.declare_entry("Rotation", "0, 0, 0", Patterns::List(Patterns::Double(), 3, 3),
                        "angle [degrees, counter-clockwise], x, y of the pivot: rotate the "
                        "outline (rectangle, polygon, trapezoid, wedge, band), e.g. a block "
                        "placed on a physical slope.");
      prm.declare_entry("Trapezoid", "0, 0, 1, 1, 90, 90",
                        Patterns::List(Patterns::Double(), 6, 6),
                        "x_left, y_base, base length, thickness, left and right "
                        "end-face angles to the base [degrees] (trapezoid).");
      prm.declare_entry("Points per cell", "0", Patterns::Integer(0, 8),
                        "Material points per cell and direction (0 = 2 for "
                        "deformable bodies, 4 for rigid ones).");
      prm.declare_entry("Initial velocity", "0; 0", Patterns::Anything(),
                        "vx; vy as functions of x, y (deal.II FunctionParser, "
                        "constant pi).");
      prm.declare_entry("Velocity function", "0; 0", Patterns::Anything(),
                        "Rigid bodies: vx; vy as functions of time t (FunctionParser).");
      prm.declare_entry("Contact normal", "0, 0", Patterns::List(Patterns::Double(), 2, 2),
                        "Rigid bodies: prescribed contact normal pointing out of the "
                        "body (0, 0 = from the nodal mass gradient).");
      prm.declare_entry("Front direction", "0, 0", Patterns::List(Patterns::Double(), 2, 2),
                        "Deformable bodies: direction of the front-toe probe; series.csv "
                        "gets <body>_front (displacement of the foremost point along it) "
                        "and <body>_front_vel (its rate of change between series rows) "
                        "(0, 0 = none).");
      prm.declare_entry("Inflow velocity", "0", Patterns::Double(0),
                        "Deformable bodies: feed the body through the grid's left face at "
                        "this speed along +x [m/s] (0 = no inflow). The nodes within "
                        "'Inflow zone' cells of the face move at it, and columns of new "
                        "points (with the body's initial or geostatic stress) enter the "
                        "layer 'Inflow layer' as the fed material advances. series.csv "
                        "gets mass_in and mass_out.");
      prm.declare_entry("Inflow layer", "0, 0", Patterns::List(Patterns::Double(), 2, 2),
                        "Deformable bodies with inflow: base y and thickness of the fed "
                        "layer [m].");
      prm.declare_entry("Inflow zone", "2", Patterns::Double(0.5),
                        "Deformable bodies with inflow: width of the feeding zone at the "
                        "left face, in cells.");
      prm.declare_entry("Reaction normalisation", "0, 1, 1",
                        Patterns::List(Patterns::Double(0), 3, 3),
                        "Rigid bodies: s_u, L and a symmetry factor for N = F/(s_u L) "
                        "x factor in series.csv (s_u = 0: not written).");
      prm.declare_entry("Initial stress", "0, 0, 0, 0",
                        Patterns::List(Patterns::Double(), 4, 4),
                        "sxx, syy, sxy, szz [Pa], tension positive "
                        "(geostatic stress replaces it where enabled).");
      prm.leave_subsection();
    }

    void declare_contact_pair(ParameterHandler &prm, const std::string &name)
    {
      prm.enter_subsection(name);
      prm.declare_entry("Soil material", "", Patterns::Anything(),
                        "The deformable material of the pair.");
      prm.declare_entry("Rigid body", "", Patterns::Anything(),
                        "The rigid body of the pair (the stiffer material).");
      prm.declare_entry("Tangential", "smooth",
                        Patterns::Selection("smooth|Coulomb|maximum shear"),
                        "smooth: no tangential correction; Coulomb: friction mu; "
                        "maximum shear: tau_max at the rigid body's boundary nodes.");
      prm.declare_entry("Friction coefficient", "0", Patterns::Double(0), "Coulomb mu.");
      prm.declare_entry("Adhesion factor", "1", Patterns::Double(0),
                        "alpha: tau_max = alpha s_u (maximum shear).");
      prm.declare_entry("Maximum shear stress", "0", Patterns::Double(0),
                        "A given tau_max [Pa] instead of alpha s_u (0 = use alpha s_u).");
      prm.declare_entry("Interface strength", "current",
                        Patterns::Selection("current|initial|reference"),
                        "The s_u of tau_max = alpha s_u when the soil's strength varies: "
                        "current: the soil's operative strength at the node (depth, rate "
                        "and softening); initial: its initial strength s_u0(z) at the node "
                        "(depth only, as a fixed limiting shear stress of an FE contact); "
                        "reference: s_u0(z) R(g_ref), its strength at the reference rate "
                        "(s_u,ref with the Herschel-Bulkley law), fixed.");
      prm.declare_entry("Penalty", "true", Patterns::Bool(),
                        "Penalty factor f_p = (1 - min(s', h)/h)^K on the normal "
                        "correction (false: plain Bardenhagen contact).");
      prm.declare_entry("Penalty power", "6", Patterns::Double(0), "K.");
      prm.declare_entry("Penalty form", "power", Patterns::Selection("power|complement"),
                        "power: f_p = (1 - s'/h)^K as written in SPEC 3; complement: "
                        "f_p = 1 - (s'/h)^K, which tends to Bardenhagen's contact as "
                        "K grows (the limit SPEC 3 states).");
      prm.declare_entry("Boundary node mass threshold", "0.51", Patterns::Double(0, 1),
                        "Boundary nodes of the rigid body: nodal mass below this "
                        "fraction of rho h^2.");
      prm.declare_entry("Shear area", "cell", Patterns::Selection("cell|soil cover|mass gradient"),
                        "Interface area of a boundary node for the maximum shear force: "
                        "cell: A = h (SPEC 3); soil cover: A = h min(1, m_s/(rho_s h^2/2)), "
                        "so nodes at the end of a contact count by the soil they carry; "
                        "mass gradient: A = |grad m_r|/rho_r at every contact node, the "
                        "length of the body's surface its shape function covers (sums to "
                        "the contact length on a surface inclined to the grid), times the "
                        "soil's cover m_s/(rho_s (h^2 - m_r/rho_r)) of the rest of its support.");
      prm.declare_entry("No separation", "false", Patterns::Bool(),
                        "Hold the normal constraint both ways (slide on a seabed).");
      prm.leave_subsection();
    }

    void declare_result(ParameterHandler &prm, const std::string &name)
    {
      prm.enter_subsection(name);
      prm.declare_entry("Column", "", Patterns::Anything(), "A series.csv column.");
      prm.declare_entry("Kind", "mean", Patterns::Selection("mean|final|peak|peak_time|min|std_over_mean"),
                        "Statistic over the rows in the window (peak_time: the time of the peak).");
      prm.declare_entry("Window column", "", Patterns::Anything(),
                        "Column that selects the rows (empty = all rows).");
      prm.declare_entry("Window", "0, 0", Patterns::List(Patterns::Double(), 2, 2),
                        "From, to: rows whose window column value lies between them.");
      prm.declare_entry("Scale", "1", Patterns::Double(), "Multiply the column by this.");
      prm.declare_entry("Reference", "", Patterns::List(Patterns::Double(), 0, 2),
                        "The published value (one number) or band (low, high) of this "
                        "result; Solver = both reports each solver's distance from it and "
                        "draws it on comparison.png (empty = none).");
      prm.leave_subsection();
    }

    void declare_output(ParameterHandler &prm)
    {
      prm.enter_subsection("Output");
      prm.declare_entry("Directory", "", Patterns::Anything(),
                        "Output folder (empty = output/<Scene name>; -o overrides).");
      prm.declare_entry("Series interval", "0", Patterns::Double(0),
                        "Simulated time between series.csv rows (0 = End time/200).");
      prm.declare_entry("Snapshot interval", "0", Patterns::Double(0),
                        "Simulated time between VTU snapshots (0 = none).");
      prm.declare_entry("Write grid", "false", Patterns::Bool(),
                        "Write the background grid (nodal mass, velocity) with each snapshot.");
      prm.declare_entry("Write final points", "false", Patterns::Bool(),
                        "Write points_final.csv at the end.");
      prm.declare_entry("Snapshot CSV", "false", Patterns::Bool(),
                        "Also write points_NNNNN.csv (the columns of points_final.csv) "
                        "with each snapshot, for scripts.");
      prm.declare_entry("Progress interval", "2", Patterns::Double(0),
                        "Wall seconds between progress lines (0 = silent).");
      prm.declare_entry("Checkpoint interval", "0", Patterns::Double(0),
                        "MPM: wall-clock seconds between writes of the whole state to "
                        "<output>/checkpoint.bin (0 = none), so that a long run that is "
                        "stopped can go on with 'geompm FILE.prm --restart' (same -o and "
                        "-s); a run that stops at Time/Maximum steps writes one too. "
                        "The file is removed when the run reaches its end.");
      prm.leave_subsection();
    }

    struct SectionNames
    {
      std::vector<std::string> materials, bodies, contacts, results;
    };

    void declare_all(ParameterHandler &prm, const SectionNames &names)
    {
      const auto &materials = names.materials;
      const auto &bodies    = names.bodies;
      prm.declare_entry("Scene name", "scene", Patterns::Anything(),
                        "Name used in the summary and the default output folder.");
      prm.declare_entry("Solver", "MPM", Patterns::Selection("MPM|FE|both"),
                        "Which solver runs the scene.");
      declare_grid(prm);
      declare_time(prm);
      declare_mpm(prm);
      declare_loads(prm);
      prm.enter_subsection("Materials");
      prm.declare_entry("Names", "", Patterns::List(Patterns::Anything()),
                        "Material names; each has a subsection of its own.");
      for (const auto &m : materials)
        declare_material(prm, m);
      prm.leave_subsection();
      prm.enter_subsection("Bodies");
      prm.declare_entry("Names", "", Patterns::List(Patterns::Anything()),
                        "Body names; each has a subsection of its own.");
      for (const auto &b : bodies)
        declare_body(prm, b);
      prm.leave_subsection();
      prm.enter_subsection("Contact");
      prm.declare_entry("Pairs", "", Patterns::List(Patterns::Anything()),
                        "Geo-contact pair names; each has a subsection of its own.");
      for (const auto &c : names.contacts)
        declare_contact_pair(prm, c);
      prm.leave_subsection();
      prm.enter_subsection("Results");
      prm.declare_entry("Names", "", Patterns::List(Patterns::Anything()),
                        "Named results written to summary.json; each has a subsection.");
      for (const auto &r : names.results)
        declare_result(prm, r);
      prm.leave_subsection();
      declare_output(prm);
    }

    // ---------------------------------------------------------------- helpers
    struct Context
    {
      std::string file;
      [[noreturn]] void fail(const std::string &entry, const std::string &what) const
      {
        throw InputError("error in " + file + ", entry '" + entry + "': " + what);
      }
    };

    std::vector<double> doubles(const std::string &s)
    {
      std::vector<double> v;
      for (const auto &t : dealii::Utilities::split_string_list(s, ','))
        v.push_back(dealii::Utilities::string_to_double(t));
      return v;
    }

    std::vector<std::string> names(const std::string &s)
    {
      return dealii::Utilities::split_string_list(s, ',');
    }

    void apply_override(ParameterHandler &prm, const std::string &o)
    {
      const auto eq = o.find('=');
      if (eq == std::string::npos)
        throw InputError("error in command-line override '" + o +
                         "': expected \"Section/Entry=value\"");
      const auto path  = dealii::Utilities::split_string_list(o.substr(0, eq), '/');
      const auto value = dealii::Utilities::trim(o.substr(eq + 1));
      if (path.empty())
        throw InputError("error in command-line override '" + o + "': empty entry name");
      for (unsigned i = 0; i + 1 < path.size(); ++i)
        prm.enter_subsection(path[i]);
      try
        {
          prm.set(path.back(), value);
        }
      catch (const std::exception &e)
        {
          for (unsigned i = 0; i + 1 < path.size(); ++i)
            prm.leave_subsection();
          throw InputError("error in command-line override '" + o +
                           "': " + user_part(e));
        }
      for (unsigned i = 0; i + 1 < path.size(); ++i)
        prm.leave_subsection();
    }

    SectionNames section_names(const std::string &file, const std::vector<std::string> &overrides)
    {
      ParameterHandler prm;
      declare_all(prm, {});
      try
        {
          prm.parse_input(file, "", /*skip_undefined=*/true);
        }
      catch (const std::exception &e)
        {
          throw InputError("error in " + file + ": " + user_part(e));
        }
      const std::vector<std::pair<std::string, std::string>> lists = {
        {"Materials", "Names"}, {"Bodies", "Names"}, {"Contact", "Pairs"}, {"Results", "Names"}};
      for (const auto &o : overrides)
        for (const auto &[sec, entry] : lists)
          if (o.rfind(sec + "/" + entry + "=", 0) == 0)
            apply_override(prm, o);
      SectionNames n;
      std::vector<std::string> *targets[] = {&n.materials, &n.bodies, &n.contacts, &n.results};
      for (unsigned i = 0; i < lists.size(); ++i)
        {
          prm.enter_subsection(lists[i].first);
          *targets[i] = names(prm.get(lists[i].second));
          prm.leave_subsection();
        }
      return n;
    }

    BoundaryType boundary_type(const std::string &s)
    {
      if (s == "fixed")
        return BoundaryType::fixed;
      if (s == "free")
        return BoundaryType::free;
      return BoundaryType::slip;
    }

    Face face(const std::string &s)
    {
      if (s == "left")
        return Face::left;
      if (s == "right")
        return Face::right;
      if (s == "bottom")
        return Face::bottom;
      return Face::top;
    }

    double polygon_area(const std::vector<std::array<double, 2>> &p)
    {
      double a = 0;
      for (unsigned i = 0; i < p.size(); ++i)
        {
          const auto &q = p[i], &r = p[(i + 1) % p.size()];
          a += q[0] * r[1] - r[0] * q[1];
        }
      return 0.5 * a;
    }

    // ------------------------------------------------------------------ parse
    Scene parse(ParameterHandler &prm, const Context &ctx, const SectionNames &section)
    {
      const auto &material_names = section.materials;
      const auto &body_names     = section.bodies;
      Scene scene;
      scene.parameter_file = ctx.file;
      scene.name           = prm.get("Scene name");
      scene.solver         = prm.get("Solver");
      prm.enter_subsection("FE");
      scene.fe.increments       = prm.get_integer("Increments");
      scene.fe.newton_tolerance = prm.get_double("Newton tolerance");
      scene.fe.max_iterations   = prm.get_integer("Maximum Newton iterations");
      scene.fe.fine_size        = prm.get_double("Fine element size");
      scene.fe.growth_ratio     = prm.get_double("Growth ratio");
      scene.fe.coarse_size      = prm.get_double("Coarse element size");
      scene.fe.remesh_interval  = prm.get_integer("Remesh interval");
      scene.fe.minimum_quality  = prm.get_double("Minimum quality");
      scene.fe.contact_penalty  = prm.get_double("Contact penalty");
      scene.fe.cell_mapping     = prm.get("State mapping") == "cell";
      scene.fe.hold_contact     = prm.get_bool("Hold contact");
      scene.fe.tensor_rate      = prm.get("Rate measure") == "tensor";
      scene.fe.linear_solver    = prm.get("Linear solver");
      scene.fe.krylov_tolerance = prm.get_double("Krylov tolerance");
      scene.fe.dynamic_time_step   = prm.get_double("Dynamic time step");
      scene.fe.slip_regularisation = prm.get_double("Slip regularisation velocity");
      if (!(scene.fe.dynamic_time_step > 0))
        ctx.fail("FE/Dynamic time step", "expected a positive time step");
      if (!(scene.fe.slip_regularisation > 0))
        ctx.fail("FE/Slip regularisation velocity", "expected a positive velocity");
      if (!(scene.fe.contact_penalty > 0))
        ctx.fail("FE/Contact penalty", "expected a positive multiple of G / Fine element size");
      prm.leave_subsection();

      prm.enter_subsection("Grid");
      {
        const auto o = doubles(prm.get("Origin"));
        scene.grid.origin = {{o[0], o[1]}};
        const auto n = doubles(prm.get("Number of cells"));
        scene.grid.n_cells   = {{unsigned(n[0]), unsigned(n[1])}};
        scene.grid.cell_size = prm.get_double("Cell size");
        if (!(scene.grid.cell_size > 0))
          ctx.fail("Grid/Cell size", "expected a positive length");
        if (double(n[0]) * n[1] > 4e8)
          ctx.fail("Grid/Number of cells", "more than 4e8 cells");
        scene.grid.boundary = {{boundary_type(prm.get("Left boundary")),
                                boundary_type(prm.get("Right boundary")),
                                boundary_type(prm.get("Bottom boundary")),
                                boundary_type(prm.get("Top boundary"))}};
      }
      prm.leave_subsection();

      prm.enter_subsection("Time");
      scene.time.end_time        = prm.get_double("End time");
      scene.time.cfl             = prm.get_double("CFL number");
      scene.time.max_steps       = prm.get_integer("Maximum steps");
      scene.time.fixed_time_step = prm.get_double("Fixed time step");
      scene.time.stop_speed      = prm.get_double("Stop speed");
      scene.time.enforce_cfl     = prm.get_bool("Enforce CFL limit");
      scene.time.stop_duration   = prm.get_double("Stop duration");
      scene.time.stop_on_fronts  = prm.get("Stop measure") == "fronts";
      scene.time.steady_window    = prm.get_double("Steady flow window");
      scene.time.steady_tolerance = prm.get_double("Steady flow tolerance");
      scene.time.steady_hold      = prm.get_double("Steady flow hold");
      if (scene.time.steady_window > 0 && !(scene.time.steady_tolerance > 0))
        ctx.fail("Time/Steady flow tolerance", "expected a positive tolerance");
      if (!(scene.time.end_time > 0))
        ctx.fail("Time/End time", "expected a positive time");
      if (!(scene.time.cfl > 0) && scene.time.fixed_time_step == 0)
        ctx.fail("Time/CFL number", "expected a value in (0, 1]");
      prm.leave_subsection();

      prm.enter_subsection("MPM");
      scene.mpm.shape_functions = prm.get("Shape functions") == "linear" ?
                                    ShapeFunctionType::linear :
                                    ShapeFunctionType::gimp;
      scene.mpm.flip_fraction      = prm.get_double("FLIP fraction");
      scene.mpm.loaded_flip_fraction = prm.get_double("Loaded points FLIP fraction");
      if (scene.mpm.loaded_flip_fraction < 0 && scene.mpm.loaded_flip_fraction != -1)
        ctx.fail("MPM/Loaded points FLIP fraction",
                 "expected -1 (the FLIP fraction) or a value in [0, 1]");
      scene.mpm.xpic_order         = prm.get_integer("XPIC order");
      scene.mpm.musl               = prm.get("Update scheme") == "MUSL";
      {
        const std::string a = prm.get("Volumetric averaging");
        scene.mpm.volumetric_averaging = a == "false" ? VolumetricAveraging::none :
                                         a == "nodal" ? VolumetricAveraging::nodal :
                                                        VolumetricAveraging::cell;
      }
      scene.mpm.density_scaling    = prm.get_double("Density scaling factor");
      scene.mpm.reference_velocity = prm.get_double("Reference velocity");
      scene.mpm.sort_interval      = prm.get_integer("Sort interval");
      scene.mpm.threads            = prm.get_integer("Threads");
      scene.mpm.maximum_speed      = prm.get_double("Maximum speed");
      scene.mpm.maximum_energy_error = prm.get_double("Maximum energy error");
      prm.leave_subsection();

      // Materials
      std::map<std::string, unsigned> material_index;
      prm.enter_subsection("Materials");
      if (material_names.empty())
        ctx.fail("Materials/Names", "no material is named; expected a list of names");
      for (const auto &name : material_names)
        {
          if (material_index.count(name))
            ctx.fail("Materials/Names", "material '" + name + "' is named twice");
          material_index[name] = scene.materials.size();
          const std::string where = "Materials/" + name + "/";
          prm.enter_subsection(name);
          MaterialSpec m;
          m.name = name;
          const std::string type = prm.get("Type");
          m.type = type == "von Mises" ? MaterialType::von_mises :
                   type == "rigid"     ? MaterialType::rigid :
                                         MaterialType::elastic;
          m.density       = prm.get_double("Density");
          m.poisson_ratio = prm.get_double("Poisson's ratio");
          const double E  = prm.get_double("Young's modulus");
          const double G  = prm.get_double("Shear modulus");
          const double G_ratio = prm.get_double("Shear modulus ratio");
          const double s_ref   = prm.get_double("Reference strength");
          if (!(m.density > 0))
            ctx.fail(where + "Density", "expected a positive density");
          if (m.type != MaterialType::rigid && int(E > 0) + int(G > 0) + int(G_ratio > 0) != 1)
            ctx.fail(where + "Young's modulus",
                     "give exactly one of 'Young's modulus', 'Shear modulus' and 'Shear "
                     "modulus ratio' (> 0)");
          if (m.poisson_ratio >= 0.5)
            ctx.fail(where + "Poisson's ratio", "expected a value below 0.5");
          m.shear_strength = prm.get_double("Undrained shear strength");
          if (s_ref > 0 && m.shear_strength > 0)
            ctx.fail(where + "Reference strength",
                     "give one of 'Undrained shear strength' and 'Reference strength'");
          if ((s_ref > 0 || G_ratio > 0) && m.type != MaterialType::von_mises)
            ctx.fail(where + (s_ref > 0 ? "Reference strength" : "Shear modulus ratio"),
                     "only a von Mises material has a strength");
          if (s_ref > 0) // s_um follows once the rate law is known (below)
            m.shear_strength = s_ref;
          m.shear_modulus = G > 0       ? G :
                            G_ratio > 0 ? G_ratio * m.shear_strength :
                                          E / (2. * (1. + m.poisson_ratio));
          if (m.type == MaterialType::von_mises && !(m.shear_strength > 0))
            ctx.fail(where + "Undrained shear strength",
                     "a von Mises material needs a positive s_u (or a Reference strength)");
          {
            StrengthLaw &l  = m.strength;
            l.s_um          = m.shear_strength;
            l.gradient      = prm.get_double("Strength gradient");
            l.datum         = prm.get_double("Strength datum");
            const auto law  = prm.get("Rate law");
            l.rate_law      = law == "log"              ? RateLaw::log :
                              law == "power"            ? RateLaw::power :
                              law == "Herschel-Bulkley" ? RateLaw::herschel_bulkley :
                                                          RateLaw::none;
            l.mu              = prm.get_double("Rate parameter mu");
            l.beta            = prm.get_double("Rate exponent beta");
            l.eta             = prm.get_double("Rate coefficient eta");
            if (s_ref > 0 && l.rate_law == RateLaw::herschel_bulkley)
              {
                // s_u,ref = (1 + eta) s_um: the strength at the reference rate
                m.shear_strength = s_ref / (1. + l.eta);
                l.s_um           = m.shear_strength;
              }
            l.reference_rate  = prm.get_double("Reference strain rate");
            l.remoulded_ratio = prm.get_double("Remoulded strength ratio");
            l.window_steps    = prm.get_integer("Rate window steps");
            m.modulus_follows_strength = prm.get_bool("Shear modulus follows strength");
            if (m.modulus_follows_strength && m.type != MaterialType::von_mises)
              ctx.fail(where + "Shear modulus follows strength",
                       "only a von Mises material has a strength for G to follow");
            l.averaging       = prm.get("Rate averaging") == "exponential" ?
                                  RateAveraging::exponential :
                                  RateAveraging::window;
            const std::string x95 = dealii::Utilities::trim(prm.get("Softening ductility xi95"));
            std::string       lower;
            for (const char ch : x95)
              lower += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
            if (lower == "inf" || lower == "infinity")
              l.xi95 = std::numeric_limits<double>::infinity();
            else
              {
                double v = -1;
                try
                  {
                    v = dealii::Utilities::string_to_double(x95);
                  }
                catch (...)
                  {
                    v = -1;
                  }
                if (!(v > 0) || !std::isfinite(v))
                  ctx.fail(where + "Softening ductility xi95",
                           "cannot use '" + x95 +
                             "'; expected a positive number, or inf for no softening");
                l.xi95 = v;
              }
            l.softening_length = prm.get_double("Softening length");
            l.nonlocal_weight  = prm.get_double("Nonlocal weight");
            if (l.softening_length > 0 && !l.needs_softening())
              ctx.fail(where + "Softening length",
                       "a nonlocal softening length needs softening (Remoulded strength "
                       "ratio < 1 and a finite Softening ductility xi95)");
            // the kernel must reach past the next cell (MPM) and element
            // (FE: its size at the structure, FE/Fine element size, or the
            // cell size where that is 0)
            const double fe_size =
              scene.fe.fine_size > 0 ? scene.fe.fine_size : scene.grid.cell_size;
            if (l.softening_length > 0 && scene.solver != "FE" &&
                l.softening_length < scene.grid.cell_size)
              ctx.fail(where + "Softening length",
                       "the nonlocal length must be at least the cell size (" +
                         std::to_string(scene.grid.cell_size) +
                         " m): a shorter kernel does not reach the next cell");
            if (l.softening_length > 0 && scene.solver != "MPM" && l.softening_length < fe_size)
              ctx.fail(where + "Softening length",
                       "the nonlocal length must be at least the FE's finest element size (" +
                         std::to_string(fe_size) +
                         " m): a shorter kernel does not reach the next element");
            if (l.rate_law != RateLaw::none && !(l.reference_rate > 0))
              ctx.fail(where + "Reference strain rate",
                       "a rate law needs a positive reference strain rate [1/s]");
            if (!(l.remoulded_ratio > 0))
              ctx.fail(where + "Remoulded strength ratio",
                       "expected a value in (0, 1] (delta_rem = 1/S_t; 1 = no softening)");
            if (m.type != MaterialType::von_mises &&
                (l.gradient != 0 || l.rate_law != RateLaw::none || l.needs_softening()))
              ctx.fail(where + "Type", "a strength gradient, rate law or softening needs "
                                       "Type = von Mises");
          }
          scene.materials.push_back(m);
          prm.leave_subsection();
        }
      prm.leave_subsection();

      // Bodies
      const double gx0 = scene.grid.origin[0], gy0 = scene.grid.origin[1];
      const double gx1 = scene.grid.x_max(), gy1 = scene.grid.y_max();
      std::map<std::string, unsigned> body_index;
      prm.enter_subsection("Bodies");
      if (body_names.empty())
        ctx.fail("Bodies/Names", "no body is named; expected a list of names");
      for (const auto &name : body_names)
        {
          if (body_index.count(name))
            ctx.fail("Bodies/Names", "body '" + name + "' is named twice");
          body_index[name]        = scene.bodies.size();
          const std::string where = "Bodies/" + name + "/";
          prm.enter_subsection(name);
          BodySpec b;
          b.name     = name;
          b.material = prm.get("Material");
          if (!material_index.count(b.material))
            ctx.fail(where + "Material",
                     "unknown material '" + b.material +
                       "'; expected one of Materials/Names");
          b.material_index  = material_index[b.material];
          b.shape           = prm.get("Shape");
          b.points_per_cell = prm.get_integer("Points per cell");
          if (b.shape == "rectangle")
            {
              const auto r = doubles(prm.get("Rectangle"));
              if (!(r[2] > r[0] && r[3] > r[1]))
                ctx.fail(where + "Rectangle",
                         "zero or negative size; expected x0 < x1 and y0 < y1");
              b.outline = {{{r[0], r[1]}}, {{r[2], r[1]}}, {{r[2], r[3]}}, {{r[0], r[3]}}};
            }
          else if (b.shape == "circle" || b.shape == "half-circle")
            {
              const auto c = doubles(prm.get("Center"));
              b.center     = {{c[0], c[1]}};
              b.radius     = prm.get_double("Radius");
              if (b.shape == "half-circle")
                b.half = prm.get("Half");
              if (!(b.radius > 0))
                ctx.fail(where + "Radius", "zero size; expected a positive radius");
            }
          else if (b.shape == "trapezoid")
            {
              auto         t  = doubles(prm.get("Trapezoid"));
              const double pi = 3.14159265358979323846;
              const double xl = t[0], yb = t[1], L = t[2], H = t[3];
              if (!(L > 0 && H > 0))
                ctx.fail(where + "Trapezoid",
                         "zero size; expected a positive base length and thickness");
              const double area = prm.get_double("Trapezoid area");
              if (area > 0)
                {
                  // symmetric: top = 2A/H - L, each end face runs (L - top)/2
                  const double top = 2. * area / H - L;
                  if (!(top > 0 && top <= L))
                    ctx.fail(where + "Trapezoid area",
                             "no symmetric trapezoid of base " + std::to_string(L) +
                               " and thickness " + std::to_string(H) + " has this area; "
                               "expected L H / 2 < A <= L H");
                  const double run = 0.5 * (L - top);
                  t[4] = t[5] = run > 0 ? std::atan(H / run) * 180. / pi : 90.;
                }
              if (!(t[4] > 0 && t[4] <= 90 && t[5] > 0 && t[5] <= 90))
                ctx.fail(where + "Trapezoid", "end-face angles must be in (0, 90] degrees");
              const double dl = H / std::tan(t[4] * pi / 180.);
              const double dr = H / std::tan(t[5] * pi / 180.);
              if (!(dl + dr < L))
                ctx.fail(where + "Trapezoid", "the end faces cross: the top would have "
                                               "negative length");
              b.outline = {{{xl, yb}}, {{xl + L, yb}}, {{xl + L - dr, yb + H}}, {{xl + dl, yb + H}}};
            }
          else if (b.shape == "wedge")
            {
              const auto   w  = doubles(prm.get("Wedge"));
              const double pi = 3.14159265358979323846;
              if (!(w[2] > 0 && w[2] < 180))
                ctx.fail(where + "Wedge", "the apex angle must be in (0, 180) degrees");
              if (!(w[3] > 0))
                ctx.fail(where + "Wedge", "zero size; expected a positive height");
              const double half_width = w[3] * std::tan(0.5 * w[2] * pi / 180.);
              const double ax = w[0], ay = w[1], top = w[1] + w[3];
              const bool   full = prm.get_bool("Full wedge");
              const std::string side = prm.get("Half");
              if (full)
                b.outline = {{{ax, ay}}, {{ax + half_width, top}}, {{ax - half_width, top}}};
              else if (side == "left")
                b.outline = {{{ax, ay}}, {{ax, top}}, {{ax - half_width, top}}};
              else
                b.outline = {{{ax, ay}}, {{ax + half_width, top}}, {{ax, top}}};
            }
          else if (b.shape == "band")
            {
              const auto   v = doubles(prm.get("Band"));
              const double dx = v[2] - v[0], dy = v[3] - v[1], len = std::hypot(dx, dy);
              if (!(len > 0 && v[4] > 0))
                ctx.fail(where + "Band", "zero size; expected two distinct points and a "
                                          "positive thickness");
              // normal to the right of the direction (below a left-to-right line)
              const double nx = dy / len * v[4], ny = -dx / len * v[4];
              b.outline = {{{v[0], v[1]}}, {{v[2], v[3]}}, {{v[2] + nx, v[3] + ny}},
                           {{v[0] + nx, v[1] + ny}}};
            }
          else // polygon
            {
              const auto pts = dealii::Utilities::split_string_list(prm.get("Vertices"), ';');
              for (const auto &p : pts)
                {
                  std::vector<double> xy;
                  try
                    {
                      xy = doubles(p);
                    }
                  catch (...)
                    {
                      xy.clear();
                    }
                  if (xy.size() != 2)
                    ctx.fail(where + "Vertices",
                             "could not read '" + p + "'; expected 'x0,y0; x1,y1; ...'");
                  b.outline.push_back({{xy[0], xy[1]}});
                }
              if (b.outline.size() < 3)
                ctx.fail(where + "Vertices", "a polygon needs at least 3 vertices");
              if (std::abs(polygon_area(b.outline)) <= 0)
                ctx.fail(where + "Vertices", "the polygon has zero area");
            }
          {
            const auto rot = doubles(prm.get("Rotation"));
            if (rot[0] != 0)
              {
                if (b.outline.empty())
                  ctx.fail(where + "Rotation", "only an outline (not a circle) can be rotated");
                const double a = rot[0] * 3.14159265358979323846 / 180.;
                const double c = std::cos(a), s = std::sin(a);
                for (auto &v : b.outline)
                  {
                    const double dx = v[0] - rot[1], dy = v[1] - rot[2];
                    v = {{rot[1] + c * dx - s * dy, rot[2] + s * dx + c * dy}};
                  }
              }
          }
          const auto bb  = b.bounding_box();
          const double eps = 1e-9 * scene.grid.cell_size;
          if (bb[0] < gx0 - eps || bb[1] < gy0 - eps || bb[2] > gx1 + eps || bb[3] > gy1 + eps)
            {
              std::ostringstream s;
              s << "the body [" << bb[0] << ", " << bb[2] << "] x [" << bb[1] << ", " << bb[3]
                << "] lies (partly) outside the grid [" << gx0 << ", " << gx1 << "] x ["
                << gy0 << ", " << gy1 << "]; expected a body inside the grid";
              const std::string entry = b.shape == "rectangle"   ? "Rectangle" :
                                        b.shape == "trapezoid"   ? "Trapezoid" :
                                        b.shape == "polygon"     ? "Vertices" :
                                        b.shape == "wedge"       ? "Wedge" :
                                        b.shape == "band"        ? "Band" :
                                                                   "Center";
              ctx.fail(where + entry, s.str());
            }
          const auto v = dealii::Utilities::split_string_list(prm.get("Initial velocity"), ';');
          if (v.size() != 2)
            ctx.fail(where + "Initial velocity", "expected two expressions 'vx; vy'");
          try
            {
              dealii::FunctionParser<2> f(2);
              f.initialize("x,y", v[0] + ";" + v[1], {{"pi", 3.14159265358979323846}});
              dealii::Point<2> p(bb[0], bb[1]);
              (void)f.value(p, 0);
            }
          catch (const std::exception &e)
            {
              ctx.fail(where + "Initial velocity",
                       "cannot parse '" + prm.get("Initial velocity") +
                         "': expected two FunctionParser expressions in x, y (" +
                         user_part(e) + ")");
            }
          b.initial_velocity = {{v[0], v[1]}};
          const auto s       = doubles(prm.get("Initial stress"));
          b.initial_stress   = {{s[0], s[1], s[2], s[3]}};
          {
            const auto   d   = doubles(prm.get("Front direction"));
            const double len = std::hypot(d[0], d[1]);
            b.front_direction = len > 0 ? std::array<double, 2>{{d[0] / len, d[1] / len}} :
                                          std::array<double, 2>{{0., 0.}};
          }
          b.rigid = scene.materials[b.material_index].type == MaterialType::rigid;
          if (b.rigid && (b.shape == "rectangle" || b.shape == "band" || b.shape == "circle" ||
                          b.shape == "half-circle"))
            {
              // Geo-contact takes its normal from the rigid mass gradient;
              // in a body thinner than a cell the two faces' gradients
              // cancel at the nodes inside it and soil falls through (a
              // block resting on a plate h/2 thick about a node row fell
              // through it within 1 s; theory 9.2). A wedge's apex or a
              // polygon's corner is left to the user.
              const double thickness =
                b.shape == "circle"      ? 2. * b.radius :
                b.shape == "half-circle" ? b.radius :
                b.shape == "band" ?
                  std::hypot(b.outline[2][0] - b.outline[1][0], b.outline[2][1] - b.outline[1][1]) :
                  std::min(b.bounding_box()[2] - b.bounding_box()[0],
                           b.bounding_box()[3] - b.bounding_box()[1]);
              if (thickness < (1. - 1e-9) * scene.grid.cell_size)
                {
                  std::ostringstream s;
                  s << "a rigid body " << thickness << " thick is thinner than the cell size "
                    << scene.grid.cell_size << ": soil passes through a body thinner than one "
                    << "cell; expected at least one cell";
                  ctx.fail(where + (b.shape == "rectangle" ? "Rectangle" :
                                    b.shape == "band"      ? "Band" :
                                                             "Radius"),
                           s.str());
                }
            }
          if (b.rigid && (b.front_direction[0] != 0 || b.front_direction[1] != 0))
            ctx.fail(where + "Front direction", "a front-toe probe needs a deformable body");
          b.inflow_velocity = prm.get_double("Inflow velocity");
          if (b.inflow_velocity > 0)
            {
              const auto l       = doubles(prm.get("Inflow layer"));
              b.inflow_base      = l[0];
              b.inflow_thickness = l[1];
              b.inflow_zone      = prm.get_double("Inflow zone");
              if (b.rigid)
                ctx.fail(where + "Inflow velocity", "inflow needs a deformable body");
              if (!(b.inflow_thickness > 0))
                ctx.fail(where + "Inflow layer", "expected a positive thickness (base, thickness)");
            }
          if (b.points_per_cell == 0)
            b.points_per_cell = b.rigid ? 4 : 2;
          {
            const auto f = dealii::Utilities::split_string_list(prm.get("Velocity function"), ';');
            if (f.size() != 2)
              ctx.fail(where + "Velocity function", "expected two expressions 'vx(t); vy(t)'");
            try
              {
                dealii::FunctionParser<1> fp(2);
                fp.initialize("t", f[0] + ";" + f[1], {{"pi", 3.14159265358979323846}});
                (void)fp.value(dealii::Point<1>(0.), 0);
              }
            catch (const std::exception &e)
              {
                ctx.fail(where + "Velocity function",
                         "cannot parse '" + prm.get("Velocity function") +
                           "': expected two FunctionParser expressions in t (" + user_part(e) + ")");
              }
            b.velocity_function = {{f[0], f[1]}};
            const auto n        = doubles(prm.get("Contact normal"));
            const double len    = std::hypot(n[0], n[1]);
            b.contact_normal    = len > 0 ? std::array<double, 2>{{n[0] / len, n[1] / len}} :
                                            std::array<double, 2>{{0., 0.}};
            const auto r           = doubles(prm.get("Reaction normalisation"));
            b.normalising_strength = r[0];
            b.normalising_length   = r[1];
            b.symmetry_factor      = r[2];
            if (r[0] > 0 && !(r[1] > 0))
              ctx.fail(where + "Reaction normalisation", "expected a positive length L");
          }
          scene.bodies.push_back(b);
          prm.leave_subsection();
        }
      prm.leave_subsection();

      prm.enter_subsection("Loads");
      {
        const auto g  = doubles(prm.get("Gravity"));
        scene.gravity = {{g[0], g[1]}};
        prm.enter_subsection("Geostatic");
        scene.geostatic.enabled       = prm.get_bool("Enabled");
        scene.geostatic.bodies        = names(prm.get("Bodies"));
        scene.geostatic.unit_weight   = prm.get_double("Unit weight");
        scene.geostatic.k0            = prm.get_double("K0");
        scene.geostatic.surface_level = prm.get_double("Surface level");
        scene.geostatic.surface_angle = prm.get_double("Surface angle");
        if (prm.get_bool("Surface from bodies"))
          {
            // each body's surface: the line at Surface angle through its
            // highest outline vertex (level at x = 0 of y - x tan a)
            const double ta = std::tan(scene.geostatic.surface_angle * 3.14159265358979323846 / 180.);
            for (auto &b : scene.bodies)
              {
                if (b.outline.empty())
                  continue;
                double level = -std::numeric_limits<double>::infinity();
                for (const auto &v : b.outline)
                  level = std::max(level, v[1] - v[0] * ta);
                b.geostatic_surface_level = level;
              }
          }
        for (const auto &b : scene.geostatic.bodies)
          if (!body_index.count(b))
            ctx.fail("Loads/Geostatic/Bodies", "unknown body '" + b + "'");
        prm.leave_subsection();
        prm.enter_subsection("Surcharge");
        const std::string body = prm.get("Body");
        if (!body.empty())
          {
            if (!body_index.count(body))
              ctx.fail("Loads/Surcharge/Body", "unknown body '" + body + "'");
            scene.surcharge.body = body_index[body];
          }
        scene.surcharge.face     = face(prm.get("Face"));
        scene.surcharge.pressure = prm.get_double("Pressure");
        scene.surcharge.follower = prm.get_bool("Follower");
        scene.surcharge.consistent = prm.get("Form") == "consistent";
        if (scene.surcharge.consistent && scene.mpm.shape_functions != ShapeFunctionType::gimp)
          ctx.fail("Loads/Surcharge/Form",
                   "'consistent' integrates over the GIMP particles' domains; expected "
                   "MPM/Shape functions = GIMP, or Form = point forces");
        prm.leave_subsection();
      }
      prm.leave_subsection();
      if (scene.time.steady_window > 0 &&
          std::none_of(scene.bodies.begin(), scene.bodies.end(),
                       [](const BodySpec &b) { return b.inflow_velocity > 0; }))
        ctx.fail("Time/Steady flow window",
                 "a steady-flow stop needs a body with an Inflow velocity");
      if (scene.time.stop_on_fronts &&
          std::none_of(scene.bodies.begin(), scene.bodies.end(),
                       [](const BodySpec &b) { return b.has_front_probe(); }))
        ctx.fail("Time/Stop measure",
                 "'fronts' needs a deformable body with a Front direction (a front-toe probe)");
      if (scene.mpm.xpic_order > 1 && scene.mpm.flip_fraction < 1 &&
          std::any_of(scene.bodies.begin(), scene.bodies.end(),
                      [](const BodySpec &b) { return b.inflow_velocity > 0; }))
        ctx.fail("MPM/XPIC order",
                 "XPIC does not yet constrain the inflow zone's nodes: use XPIC order = 1 "
                 "(PIC) or FLIP fraction = 1 in a scene with an Inflow velocity");

      prm.enter_subsection("Contact");
      for (const auto &name : section.contacts)
        {
          const std::string where = "Contact/" + name + "/";
          prm.enter_subsection(name);
          ContactPairSpec c;
          c.name                 = name;
          const std::string soil = prm.get("Soil material");
          if (!material_index.count(soil) ||
              scene.materials[material_index[soil]].type == MaterialType::rigid)
            ctx.fail(where + "Soil material",
                     "'" + soil + "' is not a deformable material of Materials/Names");
          c.material              = material_index[soil];
          const std::string rigid = prm.get("Rigid body");
          if (!body_index.count(rigid) || !scene.bodies[body_index[rigid]].rigid)
            ctx.fail(where + "Rigid body",
                     "'" + rigid + "' is not a body of Bodies/Names with a rigid material");
          c.rigid_body  = body_index[rigid];
          const auto t  = prm.get("Tangential");
          c.law         = t == "Coulomb"       ? TangentialLaw::coulomb :
                          t == "maximum shear" ? TangentialLaw::maximum_shear :
                                                 TangentialLaw::smooth;
          c.friction_coefficient = prm.get_double("Friction coefficient");
          c.adhesion_factor      = prm.get_double("Adhesion factor");
          c.maximum_shear_stress = prm.get_double("Maximum shear stress");
          const auto is       = prm.get("Interface strength");
          c.interface_strength = is == "initial"   ? InterfaceStrength::initial :
                                 is == "reference" ? InterfaceStrength::reference :
                                                     InterfaceStrength::current;
          c.penalty              = prm.get_bool("Penalty");
          c.penalty_power        = prm.get_double("Penalty power");
          c.penalty_complement   = prm.get("Penalty form") == "complement";
          c.boundary_threshold   = prm.get_double("Boundary node mass threshold");
          c.no_separation        = prm.get_bool("No separation");
          const auto area = prm.get("Shear area");
          c.shear_area    = area == "soil cover"    ? ShearArea::soil_cover :
                            area == "mass gradient" ? ShearArea::mass_gradient :
                                                      ShearArea::cell;
          if (c.law == TangentialLaw::maximum_shear && c.maximum_shear_stress == 0 &&
              scene.materials[c.material].shear_strength <= 0)
            ctx.fail(where + "Maximum shear stress",
                     "the soil has no s_u; give a maximum shear stress");
          for (const auto &other : scene.contacts)
            if (other.material == c.material && other.rigid_body == c.rigid_body)
              ctx.fail(where + "Rigid body", "pair '" + other.name + "' already joins " + soil +
                                               " and " + rigid);
          scene.contacts.push_back(c);
          prm.leave_subsection();
        }
      prm.leave_subsection();
      // every deformable material meets every rigid body through a pair
      for (const auto &b : scene.bodies)
        if (b.rigid)
          for (unsigned m = 0; m < scene.materials.size(); ++m)
            {
              if (scene.materials[m].type == MaterialType::rigid)
                continue;
              bool used = false, found = false;
              for (const auto &o : scene.bodies)
                used = used || (!o.rigid && o.material_index == m);
              for (const auto &c : scene.contacts)
                found = found || (c.material == m && scene.bodies[c.rigid_body].name == b.name);
              if (used && !found)
                ctx.fail("Contact/Pairs", "no contact pair joins material '" +
                                            scene.materials[m].name + "' and rigid body '" +
                                            b.name + "'; expected one for each such combination");
            }

      prm.enter_subsection("Results");
      for (const auto &name : section.results)
        {
          prm.enter_subsection(name);
          ResultSpec r;
          r.name          = name;
          r.column        = prm.get("Column");
          r.kind          = prm.get("Kind");
          r.window_column = prm.get("Window column");
          const auto w    = doubles(prm.get("Window"));
          r.window_from   = std::min(w[0], w[1]);
          r.window_to     = std::max(w[0], w[1]);
          r.scale         = prm.get_double("Scale");
          if (const auto ref = doubles(prm.get("Reference")); !ref.empty())
            {
              r.reference_low  = std::min(ref.front(), ref.back());
              r.reference_high = std::max(ref.front(), ref.back());
            }
          if (r.column.empty())
            ctx.fail("Results/" + name + "/Column", "expected a series.csv column name");
          scene.results.push_back(r);
          prm.leave_subsection();
        }
      prm.leave_subsection();

      prm.enter_subsection("Output");
      scene.output.directory          = prm.get("Directory");
      scene.output.series_interval    = prm.get_double("Series interval");
      scene.output.snapshot_interval  = prm.get_double("Snapshot interval");
      scene.output.write_grid         = prm.get_bool("Write grid");
      scene.output.write_final_points = prm.get_bool("Write final points");
      scene.output.snapshot_csv       = prm.get_bool("Snapshot CSV");
      scene.output.progress_interval  = prm.get_double("Progress interval");
      scene.output.checkpoint_interval = prm.get_double("Checkpoint interval");
      prm.leave_subsection();
      if (scene.output.directory.empty())
        scene.output.directory = "output/" + scene.name;
      if (scene.output.series_interval == 0)
        scene.output.series_interval = scene.time.end_time / 200.;

      std::ostringstream used;
      prm.print_parameters(used, ParameterHandler::PRM);
      scene.used_parameters = used.str();
      return scene;
    }
  } // namespace

  // ------------------------------------------------------------------ public
  Scene read_scene(const std::string &file, const std::vector<std::string> &overrides)
  {
    {
      std::ifstream in(file);
      if (!in)
        throw InputError("cannot open parameter file '" + file +
                         "'; expected a readable .prm file");
    }
    const SectionNames names = section_names(file, overrides);
    ParameterHandler   prm;
    declare_all(prm, names);
    try
      {
        prm.parse_input(file, "", /*skip_undefined=*/false);
      }
    catch (const std::exception &e)
      {
        throw InputError("error in " + file + ": " + user_part(e));
      }
    for (const auto &o : overrides)
      apply_override(prm, o);
    const Context ctx{file};
    try
      {
        return parse(prm, ctx, names);
      }
    catch (const InputError &)
      {
        throw;
      }
    catch (const std::exception &e)
      {
        throw InputError("error in " + file + ": " + user_part(e));
      }
  }

  void print_parameters(std::ostream &out, const std::string &file,
                        const std::vector<std::string> &overrides)
  {
    ParameterHandler prm;
    if (file.empty())
      {
        declare_all(prm, {{"material"}, {"body"}, {"pair"}, {"result"}});
        prm.enter_subsection("Materials");
        prm.set("Names", "material");
        prm.leave_subsection();
        prm.enter_subsection("Bodies");
        prm.set("Names", "body");
        prm.leave_subsection();
        prm.enter_subsection("Contact");
        prm.set("Pairs", "pair");
        prm.leave_subsection();
        prm.enter_subsection("Results");
        prm.set("Names", "result");
        prm.leave_subsection();
      }
    else
      {
        declare_all(prm, section_names(file, overrides));
        try
          {
            prm.parse_input(file, "", false);
          }
        catch (const std::exception &e)
          {
            throw InputError("error in " + file + ": " + user_part(e));
          }
        for (const auto &o : overrides)
          apply_override(prm, o);
      }
    prm.print_parameters(out, ParameterHandler::PRM);
  }
} // namespace geompm
