#include <geompm/base/scene_reader.h>
#include <geompm/fe/increment_loop.h>
#include <geompm/fe/linear_solver.h>
#include <geompm/fe/mesher.h>
#include <geompm/fe/planar_triangulation.h>
#include <geompm/fe/nonlocal_softening.h>
#include <geompm/fe/return_mapping.h>
#include <geompm/fe/rigid_surface.h>
#include <geompm/fe/ritss_solver.h>
#include <geompm/geometry/seeding.h>
#include <geompm/io/output.h>
#include <geompm/io/results.h>
#include <geompm/material/strength.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_out.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <tuple>

namespace geompm
{
  using namespace dealii;

  namespace
  {
    /// The state a Gauss point carries through increments and remeshes.
    /// Stress is plane strain (xx, yy, zz, xy); su0 the initial strength
    /// s_u0(z) of the material at the point's initial depth; xi the
    /// accumulated plastic shear strain (SPEC 4); gamma the maximum shear
    /// strain accumulated since the last remesh, rate the strain rate the
    /// strength uses (SPEC 5: gamma over the time since the last remesh,
    /// lagged by one increment).
    constexpr unsigned n_state = 12;
    enum StateIndex
    {
      s_xx = 0,
      s_yy,
      s_zz,
      s_xy,
      s_su0,
      s_xi,
      s_gamma,
      s_rate,
      s_exx, // the strain tensor accumulated since the last remesh
      s_eyy,
      s_exy,
      s_rate0 // the rate mapped at the last remesh
    };
  } // namespace

  struct RitssSolver::Impl
  {
    Scene              scene;
    int                soil = -1, rigid = -1; // body indices
    MaterialSpec       material;
    StrengthLaw        law;
    ContactPairSpec    contact;
    RigidSurface       surface;
    std::array<double, 4> soil_box{};
    std::array<BoundaryType, 4> face_type{}; // left, right, bottom, top of the soil
    double             fine = 0, coarse = 0, penalty = 0;
    /// floor on the plastic tangent's theta (von_mises_return): 0 (the
    /// consistent tangent) unless the increment has been cut
    double theta_floor = 0;

    Triangulation<2>          tria;
    FESystem<2>               fe{FE_SimplexP<2>(2), 2};
    // straight-sided elements: the vertices move with the increments, the
    // midside nodes stay at the edges' midpoints (an isoparametric P2
    // geometry through deal.II's MappingFEField was tried: the same N on
    // the T-bar at 1.6 x the run time)
    MappingFE<2>              mapping{FE_SimplexP<2>(1)};
    Quadrature<2>             quadrature = three_point_rule();
    DoFHandler<2>             dof{tria};
    AffineConstraints<double> constraints; // homogeneous: Newton corrections
    std::vector<types::global_dof_index> fixed_dofs;
    SparsityPattern           pattern;
    SparseMatrix<double>      matrix;
    Vector<double>            du, rhs, f_internal, f_external;
    std::vector<std::array<double, n_state>> state, trial; // per Gauss point
    std::vector<double>       cell_strength;               // mean current s_u per cell
    std::vector<double>       cell_initial_strength;       // mean s_u0(z0) per cell
    unsigned                  n_plastic = 0;
    double                    time_since_remesh = 0;

    /// A soil node on a face that can touch the structure.
    struct ContactNode
    {
      types::global_dof_index dx = 0, dy = 0;
      bool                    midside = false;
      unsigned                va = 0, vb = 0; // the edge's vertices (midside nodes)
      unsigned                cell = 0;       // a cell next to it (its s_u)
      double                  weight = 0;     // tributary length
      double                  sag = 0;        // midside: gap of the straight edge's midpoint
      Point<2>                X;              // position at the increment's start
      double                  tau_trial = 0; // tangential traction per length
      bool                    active = false, active_trial = false;
    };
    std::vector<ContactNode> contact_nodes;
    std::array<double, 2>    contact_force{{0, 0}}; // on the soil, this iteration
    unsigned                 contact_changes = 0;   // of the active set, this iteration

    explicit Impl(const Scene &s)
      : scene(s)
    {}

    [[noreturn]] void fail(const std::string &entry, const std::string &what) const
    {
      throw InputError("error in " + scene.parameter_file + ", entry '" + entry + "': " + what +
                       " (Solver = FE)");
    }

    void check_scene();
    double size_at(double x, double y) const;
    void   set_mesh(const PlanarMesh &m);
    void   setup_dofs();
    void   initial_state();
    void   start_increment();
    /// @p update_set: update the contact active set from the gaps (not
    /// before the first Newton step of an increment: the gaps then only
    /// show the structure's prescribed motion)
    double assemble(bool with_matrix, const std::array<double, 2> &rigid_increment,
                    bool update_set = true);
    void   commit();
    PlanarMesh current_mesh() const;
    /// x, y of every Gauss point of the current mesh.
    std::vector<Point<2>> gauss_points() const;
    double min_quality() const;
    /// Area-weighted mean pressure -tr(sigma)/3 over the soil, and its area.
    std::pair<double, double> mean_pressure() const;
    /// Operative strength s_u0 R(rate) D(xi) of a Gauss point's state (SPEC 4).
    double strength(const std::array<double, n_state> &s) const
    {
      return s[s_su0] * law.rate_factor(s[s_rate]) * law.softening_factor(s[s_xi]);
    }
    /// The strength that softening has taken from the soil,
    /// integral of s_u0 R (1 - D(xi)) dA (N/m per unit thickness).
    double softening_loss() const;
    /// Re-meshes the deformed domain and maps the state onto it; returns
    /// the relative change of the vertical reaction that the mapping alone
    /// causes, and in @p loss_change the relative change of
    /// softening_loss() (the mapping's diffusion of xi shows there).
    double remesh(unsigned &cells_after, double &quality_after, double &loss_change);
    std::array<double, 2> stress_reaction();
    void write_vtu(const std::string &file) const;
  };

  void RitssSolver::Impl::check_scene()
  {
    std::tie(soil, rigid) = soil_and_structure(
      scene, [this](const std::string &e, const std::string &w) { fail(e, w); });
    const auto &S = scene.bodies[soil];
    if (S.shape != "rectangle")
      fail("Bodies/" + S.name + "/Shape", "'" + S.shape + "': the FE soil must be a rectangle");
    soil_box = S.bounding_box();
    material = scene.materials[S.material_index];
    if (material.type != MaterialType::von_mises)
      fail("Materials/" + material.name + "/Type", "expected von Mises");
    law = material.strength_law();
    if (law.rate_law != RateLaw::none && law.rate_law != RateLaw::log &&
        law.rate_law != RateLaw::power && law.rate_law != RateLaw::herschel_bulkley)
      fail("Materials/" + material.name, "unknown rate law");
    const auto &g = scene.grid;
    // a soil face on a grid face takes its type; elsewhere it is free
    const double tol = 1e-9 * std::max(soil_box[2] - soil_box[0], soil_box[3] - soil_box[1]);
    const std::array<bool, 4> on_grid = {{std::abs(soil_box[0] - g.origin[0]) < tol,
                                          std::abs(soil_box[2] - g.x_max()) < tol,
                                          std::abs(soil_box[1] - g.origin[1]) < tol,
                                          std::abs(soil_box[3] - g.y_max()) < tol}};
    for (unsigned k = 0; k < 4; ++k)
      face_type[k] = on_grid[k] ? g.boundary[k] : BoundaryType::free;
    const double symmetry_x =
      face_type[0] == BoundaryType::slip ? soil_box[0] : std::numeric_limits<double>::quiet_NaN();
    try
      {
        surface = RigidSurface::from_body(scene.bodies[rigid], symmetry_x);
      }
    catch (const std::invalid_argument &e)
      {
        fail("Bodies/" + scene.bodies[rigid].name + "/Half", e.what());
      }
    bool found = false;
    for (const auto &c : scene.contacts)
      if (int(c.rigid_body) == rigid)
        {
          contact = c;
          found   = true;
        }
    contact.no_separation = contact.no_separation || scene.fe.hold_contact;
    if (!found)
      fail("Contact/Pairs", "no contact pair names the rigid body '" + scene.bodies[rigid].name + "'");
    fine   = scene.fe.fine_size > 0 ? scene.fe.fine_size : g.cell_size;
    coarse = scene.fe.coarse_size > 0 ? scene.fe.coarse_size : g.cell_size;
    if (coarse < fine)
      fail("FE/Coarse element size", "smaller than the fine element size");
    // normal and tangential penalty per unit length of contact: a multiple
    // of the constrained modulus over the fine element size
    penalty = scene.fe.contact_penalty * material.shear_modulus / fine;
  }

  double RitssSolver::Impl::size_at(const double x, const double y) const
  {
    // geometric growth by the ratio per element away from the structure:
    // s(d) = s_fine + (ratio - 1) d
    double       n[2];
    const double d = std::max(0., surface.gap(x, y, n));
    return std::min(coarse, fine + (scene.fe.growth_ratio - 1.) * d);
  }

  void RitssSolver::Impl::set_mesh(const PlanarMesh &m)
  {
    dof.clear();
    make_triangulation(m, tria);
  }

  void RitssSolver::Impl::setup_dofs()
  {
    dof.distribute_dofs(fe);
    std::vector<bool> fixed(dof.n_dofs(), false);
    std::vector<types::global_dof_index> face_dofs(fe.n_dofs_per_face());
    std::map<types::global_dof_index, unsigned> node_of; // x dof -> contact node
    contact_nodes.clear();
    cell_strength.assign(tria.n_active_cells(), law.s_um);
    cell_initial_strength.assign(tria.n_active_cells(), law.s_um);
    for (const auto &cell : dof.active_cell_iterators())
      for (const unsigned f : cell->face_indices())
        {
          if (!cell->face(f)->at_boundary())
            continue;
          const int id = cell->face(f)->boundary_id();
          cell->face(f)->get_dof_indices(face_dofs);
          const bool candidate = id == boundary_id::structure ||
                                 (id <= boundary_id::top && face_type[id] == BoundaryType::free);
          if (id <= boundary_id::top)
            for (unsigned i = 0; i < face_dofs.size(); ++i)
              {
                const unsigned c      = fe.face_system_to_component_index(i).first;
                const unsigned normal = id <= boundary_id::right ? 0 : 1;
                if (face_type[id] == BoundaryType::fixed ||
                    (face_type[id] == BoundaryType::slip && c == normal))
                  fixed[face_dofs[i]] = true;
              }
          if (!candidate)
            continue;
          // face dofs: vertex 0 (x, y), vertex 1 (x, y), the line's midside (x, y)
          const unsigned va = cell->face(f)->vertex_index(0), vb = cell->face(f)->vertex_index(1);
          for (unsigned k = 0; k < 3; ++k)
            {
              const auto dx = face_dofs[2 * k], dy = face_dofs[2 * k + 1];
              auto       it = node_of.find(dx);
              if (it == node_of.end())
                {
                  ContactNode n;
                  n.dx      = dx;
                  n.dy      = dy;
                  n.midside = k == 2;
                  n.va      = va;
                  n.vb      = vb;
                  n.cell    = cell->active_cell_index();
                  // the structure's own faces touch it at the start
                  n.active = n.active_trial = id == boundary_id::structure;
                  it        = node_of.emplace(dx, unsigned(contact_nodes.size())).first;
                  contact_nodes.push_back(n);
                }
            }
        }
    make_linear_system(dof, fixed, fixed_dofs, constraints, pattern, matrix);
    du.reinit(dof.n_dofs());
    rhs.reinit(dof.n_dofs());
    f_internal.reinit(dof.n_dofs());
    f_external.reinit(dof.n_dofs());
  }

  std::vector<Point<2>> RitssSolver::Impl::gauss_points() const
  {
    FEValues<2> fev(mapping, fe, quadrature, update_quadrature_points);
    std::vector<Point<2>> x;
    x.reserve(tria.n_active_cells() * quadrature.size());
    for (const auto &cell : dof.active_cell_iterators())
      {
        fev.reinit(cell);
        for (unsigned q = 0; q < quadrature.size(); ++q)
          x.push_back(fev.quadrature_point(q));
      }
    return x;
  }

  void RitssSolver::Impl::initial_state()
  {
    const auto &S   = scene.bodies[soil];
    const auto &geo = scene.geostatic;
    const bool  geostatic =
      geo.enabled &&
      (geo.bodies.empty() || std::find(geo.bodies.begin(), geo.bodies.end(), S.name) != geo.bodies.end());
    const auto x = gauss_points();
    state.assign(x.size(), {});
    for (std::size_t k = 0; k < x.size(); ++k)
      {
        auto &s = state[k];
        if (geostatic)
          {
            // as MpmSolver::set_initial_stress, for a level surface
            if (geo.surface_angle != 0)
              fail("Loads/Geostatic/Surface angle", "the FE takes a level surface only");
            const double level = std::isnan(S.geostatic_surface_level) ? geo.surface_level :
                                                                         S.geostatic_surface_level;
            const double sn    = -geo.unit_weight * std::max(0., level - x[k][1]);
            s[s_xx]            = geo.k0 * sn;
            s[s_yy]            = sn;
            s[s_zz]            = geo.k0 * sn;
            s[s_xy]            = 0;
          }
        else
          {
            s[s_xx] = S.initial_stress[0];
            s[s_yy] = S.initial_stress[1];
            s[s_xy] = S.initial_stress[2];
            s[s_zz] = S.initial_stress[3];
          }
        s[s_su0] = law.initial_strength(x[k][1]);
      }
    trial = state;
  }

  void RitssSolver::Impl::start_increment()
  {
    // positions and tributary lengths of the contact nodes on the current
    // geometry; a P2 edge of length L gives L/6 to each end and 2L/3 to
    // its midside node (its consistent load for a uniform traction)
    const auto &v = tria.get_vertices();
    for (auto &n : contact_nodes)
      n.weight = 0;
    std::map<types::global_dof_index, unsigned> node_of;
    for (unsigned i = 0; i < contact_nodes.size(); ++i)
      node_of[contact_nodes[i].dx] = i;
    std::vector<types::global_dof_index> face_dofs(fe.n_dofs_per_face());
    for (const auto &cell : dof.active_cell_iterators())
      for (const unsigned f : cell->face_indices())
        {
          if (!cell->face(f)->at_boundary())
            continue;
          cell->face(f)->get_dof_indices(face_dofs);
          const auto it = node_of.find(face_dofs[4]);
          if (it == node_of.end())
            continue;
          const Point<2> a = cell->face(f)->vertex(0), b = cell->face(f)->vertex(1);
          const double   L = a.distance(b);
          contact_nodes[node_of.at(face_dofs[0])].weight += L / 6;
          contact_nodes[node_of.at(face_dofs[2])].weight += L / 6;
          contact_nodes[it->second].weight += 2 * L / 3;
        }
    // positions: vertex nodes at the vertices; a midside node at its
    // edge's midpoint, which lies off a curved surface by the sagitta: its
    // gap is measured from that (sag)
    double nrm[2];
    for (auto &n : contact_nodes)
      if (n.midside)
        {
          n.X   = 0.5 * (v[n.va] + v[n.vb]);
          n.sag = surface.gap(n.X[0], n.X[1], nrm) -
                  0.5 * (surface.gap(v[n.va][0], v[n.va][1], nrm) +
                         surface.gap(v[n.vb][0], v[n.vb][1], nrm));
        }
    for (const auto &cell : dof.active_cell_iterators())
      for (const unsigned f : cell->face_indices())
        if (cell->face(f)->at_boundary())
          {
            cell->face(f)->get_dof_indices(face_dofs);
            for (unsigned k = 0; k < 2; ++k)
              {
                const auto it = node_of.find(face_dofs[2 * k]);
                if (it != node_of.end())
                  contact_nodes[it->second].X = cell->face(f)->vertex(k);
              }
          }

    // external loads on the current geometry: surcharge (a follower
    // pressure on the top faces, consistent P2 weights) and self-weight
    f_external = 0;
    const auto &sc = scene.surcharge;
    if (sc.body == soil && sc.pressure != 0)
      {
        if (sc.face != Face::top)
          fail("Loads/Surcharge/Face", "the FE takes a surcharge on the top face only");
        for (const auto &cell : dof.active_cell_iterators())
          for (const unsigned f : cell->face_indices())
            if (cell->face(f)->at_boundary() && cell->face(f)->boundary_id() == boundary_id::top)
              {
                cell->face(f)->get_dof_indices(face_dofs);
                const Point<2> a = cell->face(f)->vertex(0), b = cell->face(f)->vertex(1);
                Tensor<1, 2>   n({b[1] - a[1], a[0] - b[0]});
                if ((cell->center() - a) * n > 0)
                  n = -n;
                // -p n_out L with n = (edge normal of length L)
                const double w[3] = {1. / 6, 1. / 6, 2. / 3};
                for (unsigned k = 0; k < 3; ++k)
                  {
                    f_external(face_dofs[2 * k]) -= sc.pressure * n[0] * w[k];
                    f_external(face_dofs[2 * k + 1]) -= sc.pressure * n[1] * w[k];
                  }
              }
      }
    if (scene.gravity[0] != 0 || scene.gravity[1] != 0)
      {
        FEValues<2> fev(mapping, fe, quadrature, update_values | update_JxW_values);
        std::vector<types::global_dof_index> local(fe.n_dofs_per_cell());
        for (const auto &cell : dof.active_cell_iterators())
          {
            fev.reinit(cell);
            cell->get_dof_indices(local);
            for (unsigned i = 0; i < local.size(); ++i)
              {
                const unsigned c = fe.system_to_component_index(i).first;
                for (unsigned q = 0; q < quadrature.size(); ++q)
                  f_external(local[i]) +=
                    material.density * scene.gravity[c] * fev.shape_value(i, q) * fev.JxW(q);
              }
          }
      }
  }

  double RitssSolver::Impl::assemble(const bool with_matrix,
                                     const std::array<double, 2> &rigid_increment,
                                     const bool update_set)
  {
    FEValues<2> fev(mapping, fe, quadrature, update_gradients | update_JxW_values);
    const FEValuesExtractors::Vector disp(0);
    const unsigned nd = fe.n_dofs_per_cell(), nq = quadrature.size();
    FullMatrix<double> cell_matrix(nd, nd);
    Vector<double>     cell_rhs(nd), cell_f(nd);
    std::vector<types::global_dof_index> local(nd);
    std::vector<Tensor<2, 2>>            grad(nq);
    std::vector<SymmetricTensor<2, 3>>   B(nd);
    if (with_matrix)
      matrix = 0;
    rhs        = 0;
    f_internal = 0;
    n_plastic  = 0;
    const double G0 = material.shear_modulus, K0 = material.bulk_modulus();
    for (const auto &cell : dof.active_cell_iterators())
      {
        fev.reinit(cell);
        cell->get_dof_indices(local);
        fev[disp].get_function_gradients(du, grad);
        cell_matrix = 0;
        cell_f      = 0;
        for (unsigned q = 0; q < nq; ++q)
          {
            const std::size_t k  = cell->active_cell_index() * nq + q;
            const auto &      s0 = state[k];
            auto &            st = trial[k];
            st                   = s0;
            // moduli: G(z) = G s_u0(z)/s_um when the modulus follows the strength
            const double scale = material.modulus_follows_strength ? s0[s_su0] / law.s_um : 1.;
            const double G = G0 * scale, K = K0 * scale;
            const double su = strength(s0);
            // Jaumann rotation of the converged stress by the increment's
            // spin, elastic trial, radial return
            const auto inc = von_mises_increment(grad[q], s0[s_xx], s0[s_yy], s0[s_zz], s0[s_xy],
                                                 K, G, su, theta_floor);
            const auto &sigma = inc.stress;
            const auto &D     = inc.tangent;
            const auto &e2    = inc.strain;
            n_plastic += inc.plastic;
            st[s_xx] = sigma[0][0];
            st[s_yy] = sigma[1][1];
            st[s_zz] = sigma[2][2];
            st[s_xy] = sigma[0][1];
            st[s_xi] = s0[s_xi] + inc.dxi; // SPEC 4
            const double L[4] = {grad[q][0][0], grad[q][0][1], grad[q][1][0], grad[q][1][1]};
            st[s_gamma] = s0[s_gamma] + max_shear_strain_increment(L, 1.);
            st[s_exx]   = s0[s_exx] + e2[0][0];
            st[s_eyy]   = s0[s_eyy] + e2[1][1];
            st[s_exy]   = s0[s_exy] + e2[0][1];
            add_gauss_point(fev, q, sigma, D, with_matrix, B, cell_f, cell_matrix);
          }
        for (unsigned i = 0; i < nd; ++i)
          {
            f_internal(local[i]) += cell_f(i);
            cell_rhs(i) = -cell_f(i);
          }
        if (with_matrix)
          constraints.distribute_local_to_global(cell_matrix, cell_rhs, local, matrix, rhs);
        else
          constraints.distribute_local_to_global(cell_rhs, local, rhs);
      }
    // external loads (once per dof, not per cell)
    for (types::global_dof_index i = 0; i < dof.n_dofs(); ++i)
      if (!constraints.is_constrained(i))
        rhs(i) += f_external(i);

    // penalty node-to-surface contact with the structure at its position
    // at the end of the increment: normal force k w (-g) n on a node that
    // penetrates (g < 0), tangential traction (stick by penalty, slip at
    // the interface limit) against the slip increment
    contact_force   = {{0, 0}};
    contact_changes = 0;
    for (auto &n : contact_nodes)
      {
        const double x = n.X[0] + du(n.dx), y = n.X[1] + du(n.dy);
        double       nrm[2];
        const double g = surface.gap(x, y, nrm) - n.sag;
        // active set: a node of the set carries -k w g n whatever the
        // sign of g (it follows the surface in this Newton step); the set
        // of the next step is the nodes that penetrate now. Converged only
        // when the set no longer changes (contact_changes == 0).
        // (no separation: a node once in contact stays in the set)
        const bool in_set = n.active_trial;
        const bool next =
          update_set ? g < 0 || (contact.no_separation && (n.active || in_set)) : in_set;
        if (next != n.active_trial)
          ++contact_changes;
        n.active_trial = next;
        n.tau_trial    = 0;
        if (!in_set)
          continue;
        const double kw = penalty * n.weight;
        double       f[2] = {-kw * g * nrm[0], -kw * g * nrm[1]};
        double       Kt = 0, tx = -nrm[1], ty = nrm[0];
        double       Ktn = 0; // Coulomb: d tau / d gap (tau = mu p tanh, p = -penalty g)
        if (contact.law != TangentialLaw::smooth)
          {
            const double slip = (du(n.dx) - rigid_increment[0]) * tx + (du(n.dy) - rigid_increment[1]) * ty;
            double       limit = 0;
            if (contact.law == TangentialLaw::coulomb)
              limit = contact.friction_coefficient * std::max(0., -penalty * g);
            else if (contact.maximum_shear_stress > 0)
              limit = contact.maximum_shear_stress;
            else
              limit = contact.adhesion_factor *
                      (contact.interface_strength == InterfaceStrength::current ?
                         cell_strength[n.cell] :
                       contact.interface_strength == InterfaceStrength::reference ?
                         cell_initial_strength[n.cell] * law.rate_factor(law.reference_rate) :
                         cell_initial_strength[n.cell]);
            // regularised (rate-like) friction: tau = limit tanh(slip /
            // s_reg) with s_reg a tenth of the structure's displacement in
            // this increment, so a node that slides reaches the limit and
            // the Newton tangent stays smooth (a stick-slip return with
            // history made the active set of slipping nodes oscillate)
            // (at least 0.005 fine element sizes, the value of a full
            // increment of 0.05 elements: a cut increment right after a
            // re-mesh must absorb the mapping's out-of-balance, whose
            // normal corrections would otherwise saturate the tanh and
            // flip the traction between Newton steps)
            const double s_reg =
              std::max(0.1 * std::hypot(rigid_increment[0], rigid_increment[1]), 0.005 * fine);
            const double th = std::tanh(slip / s_reg);
            n.tau_trial     = limit * th;
            Kt              = limit / s_reg * (1 - th * th);
            if (contact.law == TangentialLaw::coulomb && g < 0)
              Ktn = -contact.friction_coefficient * penalty * th;
            f[0] -= n.weight * n.tau_trial * tx;
            f[1] -= n.weight * n.tau_trial * ty;
          }
        contact_force[0] += f[0];
        contact_force[1] += f[1];
        const types::global_dof_index d[2] = {n.dx, n.dy};
        for (unsigned a = 0; a < 2; ++a)
          if (!constraints.is_constrained(d[a]))
            rhs(d[a]) += f[a];
        if (with_matrix)
          {
            const double t[2] = {tx, ty};
            for (unsigned a = 0; a < 2; ++a)
              for (unsigned b = 0; b < 2; ++b)
                if (!constraints.is_constrained(d[a]) && !constraints.is_constrained(d[b]))
                  matrix.add(d[a], d[b], kw * nrm[a] * nrm[b] + n.weight * Kt * t[a] * t[b] +
                                           n.weight * Ktn * t[a] * nrm[b]);
          }
      }
    return rhs.l2_norm();
  }

  void RitssSolver::Impl::commit()
  {
    if (law.softening_length > 0) // regularised softening (theory 5.3)
      nonlocal_softening_update(mapping, dof, quadrature, state, trial, s_xi,
                                law.softening_length, law.nonlocal_weight);
    state = trial;
    for (auto &n : contact_nodes)
      n.active = n.active_trial;
    // move the vertices with the increment
    std::vector<bool> moved(tria.n_vertices(), false);
    for (const auto &cell : dof.active_cell_iterators())
      for (const unsigned v : cell->vertex_indices())
        if (!moved[cell->vertex_index(v)])
          {
            moved[cell->vertex_index(v)] = true;
            cell->vertex(v) += Point<2>(du(cell->vertex_dof_index(v, 0)), du(cell->vertex_dof_index(v, 1)));
          }
    // mean current strength per cell, for the interface limit
    const unsigned nq = quadrature.size();
    for (unsigned c = 0; c < tria.n_active_cells(); ++c)
      {
        // s_u0 of the soil's initial depth, carried by the Gauss points
        // through the re-meshes (the node's current y would shift a depth
        // profile with the soil's motion)
        double s = 0, s0 = 0;
        for (unsigned q = 0; q < nq; ++q)
          {
            const auto &st = state[c * nq + q];
            s += strength(st);
            s0 += st[s_su0];
          }
        cell_strength[c]         = s / nq;
        cell_initial_strength[c] = s0 / nq;
      }
  }

  PlanarMesh RitssSolver::Impl::current_mesh() const
  {
    PlanarMesh m;
    for (const auto &p : tria.get_vertices())
      m.points.push_back({{p[0], p[1]}});
    for (const auto &cell : tria.active_cell_iterators())
      {
        std::array<unsigned, 3> t = {{cell->vertex_index(0), cell->vertex_index(1), cell->vertex_index(2)}};
        if (triangle_quality(m.points[t[0]], m.points[t[1]], m.points[t[2]]) < 0)
          std::swap(t[1], t[2]);
        m.triangles.push_back(t);
        for (const unsigned f : cell->face_indices())
          if (cell->face(f)->at_boundary())
            {
              m.boundary_edges.push_back({{cell->face(f)->vertex_index(0), cell->face(f)->vertex_index(1)}});
              m.boundary_ids.push_back(cell->face(f)->boundary_id());
            }
      }
    return m;
  }

  std::pair<double, double> RitssSolver::Impl::mean_pressure() const
  {
    FEValues<2> fev(mapping, fe, quadrature, update_JxW_values);
    double      p = 0, a = 0;
    for (const auto &cell : dof.active_cell_iterators())
      {
        fev.reinit(cell);
        for (unsigned q = 0; q < quadrature.size(); ++q)
          {
            const auto &s = state[cell->active_cell_index() * quadrature.size() + q];
            p -= (s[s_xx] + s[s_yy] + s[s_zz]) / 3 * fev.JxW(q);
            a += fev.JxW(q);
          }
      }
    return {p / a, a};
  }

  double RitssSolver::Impl::min_quality() const
  {
    double q = 1;
    for (const auto &cell : tria.active_cell_iterators())
      {
        const auto a = cell->vertex(0), b = cell->vertex(1), c = cell->vertex(2);
        q = std::min(q, std::abs(triangle_quality({{a[0], a[1]}}, {{b[0], b[1]}}, {{c[0], c[1]}})));
      }
    return q;
  }

  std::array<double, 2> RitssSolver::Impl::stress_reaction()
  {
    // the force the soil's stresses put on the contact nodes that touch
    // the structure (no increment): -sum of f_internal - f_external there
    du = 0;
    start_increment();
    assemble(false, {{0, 0}}, false);
    std::array<double, 2> r{{0, 0}};
    for (const auto &n : contact_nodes)
      if (n.active)
        {
          r[0] += f_internal(n.dx) - f_external(n.dx);
          r[1] += f_internal(n.dy) - f_external(n.dy);
        }
    return r;
  }

  double RitssSolver::Impl::softening_loss() const
  {
    if (!law.needs_softening())
      return 0;
    // 3-point Gauss on straight-sided triangles: equal weights, area / 3
    const unsigned nq   = quadrature.size();
    double         loss = 0;
    for (const auto &cell : tria.active_cell_iterators())
      {
        const double w = cell->measure() / nq;
        for (unsigned q = 0; q < nq; ++q)
          {
            const auto &s = state[cell->active_cell_index() * nq + q];
            loss += w * s[s_su0] * law.rate_factor(s[s_rate]) * (1 - law.softening_factor(s[s_xi]));
          }
      }
    return loss;
  }

  double RitssSolver::Impl::remesh(unsigned &cells_after, double &quality_after, double &loss_change)
  {
    // old mesh, its Gauss-point state recovered at the vertices: each
    // cell's linear field through its 3 Gauss points evaluated at its
    // vertices, averaged over the cells at a vertex by area
    const PlanarMesh old      = current_mesh();
    const auto       old_state = state;
    std::vector<std::array<unsigned, 3>> old_cells; // deal.II's vertex order
    for (const auto &cell : tria.active_cell_iterators())
      old_cells.push_back({{cell->vertex_index(0), cell->vertex_index(1), cell->vertex_index(2)}});
    const auto       before   = stress_reaction();
    const double     loss_before = softening_loss();
    const unsigned   nq       = quadrature.size();
    FullMatrix<double> A(3, 3), Ainv(3, 3);
    for (unsigned q = 0; q < nq; ++q)
      {
        A(q, 0) = 1;
        A(q, 1) = quadrature.point(q)[0];
        A(q, 2) = quadrature.point(q)[1];
      }
    Ainv.invert(A);
    const double ref_vertex[3][2] = {{0, 0}, {1, 0}, {0, 1}};
    double       E[3][3]; // vertex value = sum_q E[v][q] value_q
    for (unsigned v = 0; v < 3; ++v)
      for (unsigned q = 0; q < 3; ++q)
        E[v][q] = Ainv(0, q) + ref_vertex[v][0] * Ainv(1, q) + ref_vertex[v][1] * Ainv(2, q);
    std::vector<std::array<double, n_state>> nodal(old.points.size(), std::array<double, n_state>{});
    std::vector<double> nodal_weight(old.points.size(), 0);
    {
      unsigned c = 0;
      for (const auto &cell : tria.active_cell_iterators())
        {
          const double area = cell->measure();
          for (unsigned v = 0; v < 3; ++v)
            {
              const unsigned gv = cell->vertex_index(v);
              for (unsigned s = 0; s < n_state; ++s)
                {
                  double val = 0;
                  for (unsigned q = 0; q < nq; ++q)
                    val += E[v][q] * state[c * nq + q][s];
                  nodal[gv][s] += area * val;
                }
              nodal_weight[gv] += area;
            }
          ++c;
        }
    }
    for (std::size_t v = 0; v < nodal.size(); ++v)
      if (nodal_weight[v] > 0)
        for (auto &x : nodal[v])
          x /= nodal_weight[v];
    // the softening and strain histories are positive by nature
    // new mesh from the boundary loops
    const SizeFunction size = [this](double x, double y) { return size_at(x, y); };
    auto               loops = boundary_loops(old);
    for (auto &L : loops)
      L = coarsen_loop(L, size);
    const PlanarMesh fresh = mesh_loops(loops, size);
    set_mesh(fresh);
    setup_dofs();
    // map: each new Gauss point finds the old triangle around it (bucket
    // search), the state is the linear interpolation of the recovered
    // vertex values
    double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
    for (const auto &p : old.points)
      {
        xmin = std::min(xmin, p[0]);
        xmax = std::max(xmax, p[0]);
        ymin = std::min(ymin, p[1]);
        ymax = std::max(ymax, p[1]);
      }
    const double   bucket = std::max(fine, std::sqrt((xmax - xmin) * (ymax - ymin) / old.triangles.size()) * 2);
    const unsigned nx = unsigned((xmax - xmin) / bucket) + 1, ny = unsigned((ymax - ymin) / bucket) + 1;
    std::vector<std::vector<unsigned>> buckets(nx * ny);
    for (unsigned t = 0; t < old.triangles.size(); ++t)
      {
        double bx0 = 1e300, by0 = 1e300, bx1 = -1e300, by1 = -1e300;
        for (const unsigned v : old.triangles[t])
          {
            bx0 = std::min(bx0, old.points[v][0]);
            bx1 = std::max(bx1, old.points[v][0]);
            by0 = std::min(by0, old.points[v][1]);
            by1 = std::max(by1, old.points[v][1]);
          }
        for (unsigned i = unsigned((bx0 - xmin) / bucket); i <= std::min(nx - 1, unsigned((bx1 - xmin) / bucket)); ++i)
          for (unsigned j = unsigned((by0 - ymin) / bucket); j <= std::min(ny - 1, unsigned((by1 - ymin) / bucket)); ++j)
            buckets[j * nx + i].push_back(t);
      }
    auto barycentric = [&](const unsigned t, const Point<2> &p, double l[3]) {
      const auto & a = old.points[old.triangles[t][0]], &b = old.points[old.triangles[t][1]],
                  &c = old.points[old.triangles[t][2]];
      const double det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
      l[1]             = ((p[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (p[1] - a[1])) / det;
      l[2]             = ((b[0] - a[0]) * (p[1] - a[1]) - (p[0] - a[0]) * (b[1] - a[1])) / det;
      l[0]             = 1 - l[1] - l[2];
      return std::min({l[0], l[1], l[2]});
    };
    const auto x = gauss_points();
    state.assign(x.size(), {});
    for (std::size_t k = 0; k < x.size(); ++k)
      {
        const int i = std::clamp(int((x[k][0] - xmin) / bucket), 0, int(nx) - 1);
        const int j = std::clamp(int((x[k][1] - ymin) / bucket), 0, int(ny) - 1);
        double    best = -1e300, lb[3] = {1. / 3, 1. / 3, 1. / 3};
        unsigned  tb = 0;
        for (int ring = 0; ring < 3 && best < -1e-9; ++ring)
          for (int ii = i - ring; ii <= i + ring; ++ii)
            for (int jj = j - ring; jj <= j + ring; ++jj)
              {
                if (ii < 0 || jj < 0 || ii >= int(nx) || jj >= int(ny))
                  continue;
                for (const unsigned t : buckets[jj * nx + ii])
                  {
                    double       l[3];
                    const double m = barycentric(t, x[k], l);
                    if (m > best)
                      {
                        best = m;
                        tb   = t;
                        std::copy(l, l + 3, lb);
                      }
                  }
              }
        // clamp to the triangle (a point just outside the old polygon)
        for (double &l : lb)
          l = std::max(l, 0.);
        const double sum = lb[0] + lb[1] + lb[2];
        if (scene.fe.cell_mapping)
          {
            // the old cell's own linear field through its 3 Gauss points,
            // at the point's reference coordinates in that cell
            const bool   swapped = old_cells[tb][1] != old.triangles[tb][1];
            const double xi = (swapped ? lb[2] : lb[1]) / sum, eta = (swapped ? lb[1] : lb[2]) / sum;
            for (unsigned s = 0; s < n_state; ++s)
              {
                double v = 0;
                for (unsigned q = 0; q < nq; ++q)
                  v += (Ainv(0, q) + xi * Ainv(1, q) + eta * Ainv(2, q)) * old_state[tb * nq + q][s];
                state[k][s] = v;
              }
          }
        else
          for (unsigned s = 0; s < n_state; ++s)
            {
              double v = 0;
              for (unsigned a = 0; a < 3; ++a)
                v += lb[a] / sum * nodal[old.triangles[tb][a]][s];
              state[k][s] = v;
            }
        auto &st = state[k];
        st[s_xi] = std::max(0., st[s_xi]);
        st[s_rate] = std::max(0., st[s_rate]);
        // the recovery extrapolates to the vertices, which can leave a
        // mapped stress outside the yield surface: return it radially
        const double su = strength(st);
        const double p  = (st[s_xx] + st[s_yy] + st[s_zz]) / 3;
        const double dx = st[s_xx] - p, dy = st[s_yy] - p, dz = st[s_zz] - p;
        const double q  = std::sqrt(0.5 * (dx * dx + dy * dy + dz * dz) + st[s_xy] * st[s_xy]);
        if (q > su)
          {
            const double f = su / q;
            st[s_xx]       = p + f * dx;
            st[s_yy]       = p + f * dy;
            st[s_zz]       = p + f * dz;
            st[s_xy] *= f;
          }
      }
    // the strain rate restarts from the mapped rate; the accumulated strain
    // of the new interval from zero
    for (auto &s : state)
      {
        s[s_rate]  = std::max(0., s[s_rate]);
        s[s_rate0] = s[s_rate];
        s[s_gamma] = s[s_exx] = s[s_eyy] = s[s_exy] = 0;
      }
    time_since_remesh = 0;
    trial = state;
    // the contact's active set: the nodes that touch (or penetrate)
    du = 0;
    start_increment();
    // (a held contact takes the nodes within 1 % of an element of the
    // surface; a tension-free one only the penetrating nodes: a node just
    // off the surface in the set would pull the soil with -k w g)
    const double touch = contact.no_separation ? 0.01 * fine : 0.;
    for (auto &n : contact_nodes)
      {
        double nrm[2];
        n.active       = surface.gap(n.X[0], n.X[1], nrm) - n.sag < touch;
        n.active_trial = n.active;
      }
    commit(); // zero increment: cell strengths of the mapped state
    const auto after = stress_reaction();
    loss_change      = loss_before > 0 ? (softening_loss() - loss_before) / loss_before : 0;
    cells_after      = tria.n_active_cells();
    quality_after    = min_quality();
    return std::abs(before[1]) > 0 ? (after[1] - before[1]) / std::abs(before[1]) : 0;
  }

  void RitssSolver::Impl::write_vtu(const std::string &file) const
  {
    const unsigned nq = quadrature.size();
    const unsigned nc = tria.n_active_cells();
    std::vector<Vector<double>> fields(7, Vector<double>(nc));
    const char *names[7] = {"sxx", "syy", "szz", "sxy", "su", "plastic_shear_strain", "shear_strain_rate"};
    for (unsigned c = 0; c < nc; ++c)
      for (unsigned q = 0; q < nq; ++q)
        {
          const auto &s = state[c * nq + q];
          fields[0][c] += s[s_xx] / nq;
          fields[1][c] += s[s_yy] / nq;
          fields[2][c] += s[s_zz] / nq;
          fields[3][c] += s[s_xy] / nq;
          fields[4][c] += strength(s) / nq;
          fields[5][c] += s[s_xi] / nq;
          fields[6][c] += s[s_rate] / nq;
        }
    DataOut<2> out;
    out.attach_triangulation(tria);
    for (unsigned f = 0; f < fields.size(); ++f)
      out.add_data_vector(fields[f], names[f], DataOut<2>::type_cell_data);
    out.build_patches(mapping);
    std::ofstream os(file);
    out.write_vtu(os);
  }

  RitssSolver::RitssSolver(const Scene &scene)
    : impl_(std::make_unique<Impl>(scene))
  {}

  RitssSolver::~RitssSolver() = default;

  int RitssSolver::run()
  {
    using clock   = std::chrono::steady_clock;
    const auto t0 = clock::now();
    auto &     I  = *impl_;
    const auto &scene = I.scene;
    const std::string dir = open_run_directory(scene.output.directory, scene.used_parameters);
    I.check_scene();
    const auto &R = scene.bodies[I.rigid];
    I.set_mesh(mesh_rectangle_less_body(I.soil_box, R.center, R.radius, R.outline,
                                        [&I](double x, double y) { return I.size_at(x, y); }));
    I.setup_dofs();
    I.initial_state();
    I.commit(); // cell strengths
    const auto     velocity = rigid_body_velocity(R);
    const unsigned n_inc    = scene.fe.increments;
    const double   dt       = scene.time.end_time / n_inc;
    std::cout << "geompm: scene '" << scene.name << "' (FE RITSS, P2 triangles), "
              << I.tria.n_active_cells() << " cells x " << I.quadrature.size() << " Gauss points, "
              << I.dof.n_dofs() << " DoFs, " << n_inc
              << " increments, remesh every " << scene.fe.remesh_interval << "\n"
              << "         output in " << dir << std::endl;

    const std::string        b    = R.name;
    std::vector<std::string> cols = {"time", "step", "newton_iterations", "plastic_points",
                                     b + "_disp_x", b + "_disp_y", b + "_Fx", b + "_Fy",
                                     "cells", "min_quality", "contact_nodes", "mean_pressure",
                                     "soil_area"};
    const bool normalised = R.normalising_strength > 0;
    if (normalised)
      for (const char *q : {"_Nx", "_Ny"})
        cols.push_back(b + q);
    SeriesWriter series;
    series.open(dir + "/series.csv", cols);
    std::ofstream remeshes(dir + "/remeshes.csv");
    remeshes << "step,time,cells_before,min_quality_before,cells_after,min_quality_after,"
                "mapping_reaction_change,mapping_softening_loss_change\n";
    std::vector<std::vector<double>> rows;
    auto write_row = [&](const double t, const unsigned step, const unsigned its, const double ux,
                         const double uy) {
      // the soil's force on the structure: minus the contact forces on the soil
      const double fx = -I.contact_force[0], fy = -I.contact_force[1];
      unsigned touching = 0;
      for (const auto &n : I.contact_nodes)
        touching += n.active;
      const auto [pressure, area] = I.mean_pressure();
      std::vector<double> row = {t, double(step), double(its), double(I.n_plastic), ux, uy, fx, fy,
                                 double(I.tria.n_active_cells()), I.min_quality(), double(touching),
                                 pressure, area};
      if (normalised)
        {
          const double n = R.symmetry_factor / (R.normalising_strength * R.normalising_length);
          row.push_back(fx * n);
          row.push_back(fy * n);
        }
      series.write_row(row);
      rows.push_back(row);
    };
    write_row(0, 0, 0, 0, 0);

    LinearSolver linear(scene.fe.linear_solver, scene.fe.krylov_tolerance);
    std::array<double, 2> ux{{0, 0}};
    unsigned    n_remesh      = 0;
    double      worst_quality = 1, worst_mapping = 0, mapping_loss_change_sum = 0;
    auto        last_progress = clock::now();
    double         assemble_seconds = 0, solve_seconds = 0, remesh_seconds = 0;
    unsigned       factorisations = 0;
    Vector<double> delta, last_du;
    double         last_h = 0; // 0: no predictor (start, or a new mesh)
    // One increment from t to t + h: Newton from the last increment's
    // displacements (scaled) as predictor; a step that raises the
    // residual more than twofold is halved (up to 4 times). Returns the
    // iterations, or 0 when it did not converge.
    auto increment = [&](const double t, const double h, const bool rescue) -> unsigned {
      const auto                  v   = velocity(t + 0.5 * h);
      const std::array<double, 2> inc = {{v[0] * h, v[1] * h}};
      I.theta_floor = tangent_floor(h, dt);
      I.surface.set_displacement({{ux[0] + inc[0], ux[1] + inc[1]}});
      I.du = 0;
      if (last_h > 0 && last_du.size() == I.du.size())
        {
          I.du.add(h / last_h, last_du);
          for (const auto i : I.fixed_dofs)
            I.du(i) = 0;
        }
      delta.reinit(I.dof.n_dofs());
      double   r_prev = 1e300, lambda = 1;
      // a rising residual halves the step: any rise with friction (its
      // saturating law overshoots), a twofold one otherwise
      double   backtrack_ratio = I.contact.law == TangentialLaw::smooth ? 2. : 1.;
      unsigned backtracks = 0, max_backtracks = 4;
      // rescue pass (run_increments, after every cut has failed): a
      // residual that stalls (Gauss points or contact nodes switching
      // between two states in a cycle, the full Newton step jumping
      // across the kink each time): after 3 steps that lower it by less
      // than a factor 0.7, every rise is halved and the new steps damped
      // until the residual is a hundredth of where it stalled
      unsigned stalled = 0;
      double   damping = 1, r_stalled = 0;
      for (auto &n : I.contact_nodes)
        n.active_trial = n.active;
      // strain rate of the strength: the maximum shear strain since the
      // last remesh over its time (lagged by one increment), the rate of
      // the last interval filling in while the new one is shorter than a
      // full interval T: (gamma + rate0 max(0, T - t)) / max(T, t).
      // gamma is the sum of the increments' maximum shear strains, or
      // (Rate measure = tensor) the maximum shear of the strain tensor
      // accumulated since the remesh (small-strain RITSS: smaller where
      // the principal axes turn)
      if (I.law.needs_rate_history())
        {
          const double T  = std::max(1, int(scene.fe.remesh_interval)) * dt;
          const double ts = I.time_since_remesh;
          for (auto &s : I.state)
            {
              const double L[4] = {s[s_exx], s[s_exy], s[s_exy], s[s_eyy]};
              const double g = scene.fe.tensor_rate ? max_shear_strain_increment(L, 1.) : s[s_gamma];
              s[s_rate] = (g + s[s_rate0] * std::max(0., T - ts)) / std::max(T, ts);
            }
        }
      for (unsigned its = 0; its < scene.fe.max_iterations; ++its)
        {
          // the active set follows the gaps from the first step on, and is
          // frozen after 6 steps (a node at zero contact pressure can
          // otherwise toggle for ever); a node left out enters next increment
          const auto   a0 = clock::now();
          const double r = I.assemble(true, inc, its > 0 && its <= 6);
          assemble_seconds += std::chrono::duration<double>(clock::now() - a0).count();
          if (std::getenv("GEOMPM_FE_DEBUG"))
            std::cerr << "  t " << t << " h " << h << " iteration " << its << " |r| = " << r
                      << " |f| = " << I.f_internal.l2_norm() << " plastic " << I.n_plastic
                      << " contact " << I.contact_force[1] << " set changes " << I.contact_changes
                      << std::endl;
          if (!std::isfinite(r))
            return 0;
          if (its > 0 && I.contact_changes == 0 &&
              r <= scene.fe.newton_tolerance * std::max(I.f_internal.l2_norm(), 1e-300))
            return its + 1;
          if (rescue && its > 4 && r > 0.7 * r_prev && ++stalled == 3)
            {
              backtrack_ratio = 1;
              max_backtracks += 8;
              damping   = 0.5;
              r_stalled = r;
            }
          if (damping < 1 && r < 0.01 * r_stalled)
            damping = 1;
          if (its > 1 && r > backtrack_ratio * r_prev && backtracks < max_backtracks)
            {
              lambda *= 0.5;
              I.du.add(-lambda, delta); // back to half the last step
              ++backtracks;
              continue;
            }
          // the factorisation (most of the run time) is renewed in the
          // first two steps and whenever the residual falls by less than
          // a factor 0.3; otherwise the last one serves (modified Newton)
          const bool refactor = its <= 1 || r > 0.3 * r_prev || backtracks > 0;
          r_prev = r;
          lambda = 1;
          const auto s0 = clock::now();
          try
            {
              if (refactor)
                {
                  linear.factorise(I.matrix, I.dof);
                  ++factorisations;
                }
              linear.solve(delta, I.rhs);
            }
          catch (const SolverControl::NoConvergence &)
            {
              return 0; // GMRES (Linear solver = AMG) did not converge: cut
            }
          solve_seconds += std::chrono::duration<double>(clock::now() - s0).count();
          I.constraints.distribute(delta);
          if (damping < 1)
            delta *= damping;
          I.du += delta;
        }
      return 0;
    };
    const double t_end = scene.time.end_time;
    I.start_increment();
    const auto loop = run_increments(
      t_end, dt, scene.fe.max_iterations, increment,
      [&](const double t0_inc, const double h, const unsigned its, const IncrementLoop &L) {
        const auto v = velocity(t0_inc + 0.5 * h);
        ux[0] += v[0] * h;
        ux[1] += v[1] * h;
        last_du = I.du;
        last_h  = h;
        I.commit();
        I.time_since_remesh += h;
        const double t = t0_inc + h;
        write_row(t, L.steps, its, ux[0], ux[1]);
        const double quality = I.min_quality();
        worst_quality        = std::min(worst_quality, quality);
        if (t < t_end * (1 - 1e-12) &&
            ((scene.fe.remesh_interval > 0 && L.steps % scene.fe.remesh_interval == 0) ||
             quality < scene.fe.minimum_quality))
          {
            const unsigned cells_before = I.tria.n_active_cells();
            unsigned       cells_after  = 0;
            double         q_after      = 0;
            const auto     r0           = clock::now();
            double         loss_change  = 0;
            const double   change       = I.remesh(cells_after, q_after, loss_change);
            remesh_seconds += std::chrono::duration<double>(clock::now() - r0).count();
            last_h = 0; // the predictor's dofs are gone
            ++n_remesh;
            worst_mapping = std::max(worst_mapping, std::abs(change));
            remeshes << L.steps << ',' << t << ',' << cells_before << ',' << quality << ','
                     << cells_after << ',' << q_after << ',' << change << ',' << loss_change << '\n';
            mapping_loss_change_sum += loss_change;
          }
        I.start_increment();
        if (scene.output.progress_interval > 0 &&
            std::chrono::duration<double>(clock::now() - last_progress).count() >=
              scene.output.progress_interval)
          {
            last_progress = clock::now();
            std::cout << "  t = " << t << " / " << t_end << "  increment " << L.steps
                      << "  Newton " << its << "  remeshes " << n_remesh << "  cells "
                      << I.tria.n_active_cells() << "  F = " << rows.back()[7] << std::endl;
          }
      },
      true); // a failed increment gets a rescue pass with damped Newton
    I.write_vtu(dir + "/fe_final.vtu");
    {
      // the Gauss points' state, for scripts
      std::ofstream gp(dir + "/gauss_points.csv");
      gp << "x,y,sxx,syy,szz,sxy,su0,xi,gamma,rate,exx,eyy,exy,rate0\n";
      const auto x = I.gauss_points();
      for (std::size_t k = 0; k < x.size(); ++k)
        {
          gp << x[k][0] << ',' << x[k][1];
          for (const double v : I.state[k])
            gp << ',' << v;
          gp << '\n';
        }
    }
    const double wall = std::chrono::duration<double>(clock::now() - t0).count();
    JsonObject   j    = fe_summary(scene, loop, wall, I.tria.n_active_cells(), I.dof.n_dofs());
    j      .add("remeshes", n_remesh)
      .add("assembly_seconds", assemble_seconds)
      .add("solver_seconds", solve_seconds)
      .add("factorisations", factorisations)
      .add("krylov_iterations", linear.krylov_iterations())
      .add("remesh_seconds", remesh_seconds)
      .add("worst_quality", worst_quality)
      .add("worst_mapping_reaction_change", worst_mapping)
      .add("mean_mapping_softening_loss_change", n_remesh > 0 ? mapping_loss_change_sum / n_remesh : 0.)
      .add("element", "P2 triangle (FE_SimplexP(2)), 3-point Gauss; RITSS remeshing (gmsh)");
    JsonObject r;
    for (const auto &spec : scene.results)
      r.add(spec.name, named_result(spec, cols, rows));
    j.add("results", r);
    j.write(dir + "/summary.json");
    std::cout << "geompm: " << loop.status << " after " << loop.steps << " increments ("
              << loop.cuts << " cut, " << loop.rescues << " rescued), " << n_remesh << " remeshes, " << loop.iterations
              << " Newton iterations, wall " << wall << " s" << std::endl;
    return loop.status == "completed" ? 0 : 3;
  }
} // namespace geompm
