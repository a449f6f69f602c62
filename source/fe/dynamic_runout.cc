// Dynamic FE mode for the run-out (SPEC 5): implicit Newmark (average
// acceleration) on P2 triangles, updated Lagrangian, a rigid seabed plane
// with no separation and a regularised maximum-shear interface. See
// include/geompm/fe/dynamic_runout.h.
#include <geompm/base/scene_reader.h>
#include <geompm/fe/dynamic_runout.h>
#include <geompm/fe/increment_loop.h>
#include <geompm/fe/linear_solver.h>
#include <geompm/fe/mesher.h>
#include <geompm/fe/planar_triangulation.h>
#include <geompm/fe/nonlocal_softening.h>
#include <geompm/fe/return_mapping.h>
#include <geompm/io/output.h>
#include <geompm/io/results.h>
#include <geompm/material/strength.h>

#include <deal.II/base/function_parser.h>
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
#include <limits>
#include <map>
#include <sstream>

namespace geompm
{
  using namespace dealii;

  namespace
  {
    /// Gauss-point state: plane-strain stress (tension positive), the
    /// initial strength s_u0(z0) and the plastic shear strain xi (SPEC 4).
    constexpr unsigned n_state = 6;
    enum StateIndex
    {
      s_xx = 0,
      s_yy,
      s_zz,
      s_xy,
      s_su0,
      s_xi
    };
  } // namespace

  bool is_dynamic_runout_scene(const Scene &scene)
  {
    if (scene.gravity[0] == 0 && scene.gravity[1] == 0)
      return false;
    unsigned soils = 0, seabeds = 0, others = 0;
    for (const auto &b : scene.bodies)
      if (!b.rigid)
        ++soils;
      else if (b.contact_normal[0] == 0 && b.contact_normal[1] == 1 &&
               b.velocity_function[0] == "0" && b.velocity_function[1] == "0")
        ++seabeds;
      else
        ++others;
    return soils == 1 && seabeds == 1 && others == 0;
  }

  struct DynamicRunoutSolver::Impl
  {
    Scene           scene;
    int             soil = -1, seabed = -1;
    MaterialSpec    material;
    StrengthLaw     law;
    bool            elastic = false;
    ContactPairSpec contact;
    double          tau_max = 0, v_reg = 1e-3, y_seabed = 0, size = 0.5;

    Triangulation<2>          tria;
    FESystem<2>               fe{FE_SimplexP<2>(2), 2};
    MappingFE<2>              mapping{FE_SimplexP<2>(1)};
    Quadrature<2>             quadrature = three_point_rule();
    DoFHandler<2>             dof{tria};
    AffineConstraints<double> constraints; // homogeneous, on the base y dofs
    SparsityPattern           pattern;
    SparseMatrix<double>      matrix;
    Vector<double>            du, v, a, u, rhs, f_internal, f_gravity, f_friction, target;
    std::vector<FullMatrix<double>>          cell_mass; // constant: straight P2 elements
    std::vector<std::array<double, n_state>> state, trial;
    std::vector<unsigned>                    component; // per dof
    std::vector<types::global_dof_index>     partner;   // x dof <-> y dof of a node
    std::vector<bool>                        base_vertex;
    std::vector<types::global_dof_index>     base_y;    // constrained dofs
    std::vector<types::global_dof_index>     friction_x;
    std::vector<double>                      friction_w; // tributary lengths
    unsigned n_plastic = 0;
    bool     zero_strain = false; ///< assemble: the stress at the converged state (no increment)
    double   remap_kinetic_change = 0; ///< sum of the re-meshes' kinetic energy jumps

    explicit Impl(const Scene &s)
      : scene(s)
    {}

    [[noreturn]] void fail(const std::string &entry, const std::string &what) const
    {
      throw InputError("error in " + scene.parameter_file + ", entry '" + entry + "': " + what +
                       " (Solver = FE, dynamic run-out mode)");
    }

    double strength(const std::array<double, n_state> &s) const
    {
      return elastic ? std::numeric_limits<double>::max() :
                       s[s_su0] * law.softening_factor(s[s_xi]);
    }

    void check_scene()
    {
      for (unsigned b = 0; b < scene.bodies.size(); ++b)
        (scene.bodies[b].rigid ? seabed : soil) = int(b);
      const auto &S = scene.bodies[soil];
      if (S.outline.size() < 3)
        fail("Bodies/" + S.name + "/Shape", "'" + S.shape + "': expected a polygonal outline");
      material = scene.materials[S.material_index];
      elastic  = material.type == MaterialType::elastic;
      if (material.type != MaterialType::von_mises && !elastic)
        fail("Materials/" + material.name + "/Type", "expected von Mises or elastic");
      law = material.strength_law();
      if (law.needs_rate_history())
        fail("Materials/" + material.name, "rate laws are not in the dynamic FE mode yet");
      y_seabed = scene.bodies[seabed].bounding_box()[3];
      bool found = false;
      for (const auto &c : scene.contacts)
        if (int(c.rigid_body) == seabed)
          {
            contact = c;
            found   = true;
          }
      if (!found)
        fail("Contact/Pairs", "no contact pair names the seabed '" + scene.bodies[seabed].name + "'");
      if (!contact.no_separation)
        fail("Contact/" + contact.name + "/No separation",
             "the dynamic FE mode holds the base on the seabed; expected true");
      if (contact.law == TangentialLaw::coulomb)
        fail("Contact/" + contact.name + "/Tangential", "Coulomb is not in the dynamic FE mode");
      if (contact.law == TangentialLaw::maximum_shear)
        tau_max = contact.maximum_shear_stress > 0 ? contact.maximum_shear_stress :
                                                     contact.adhesion_factor * law.s_um;
      v_reg = scene.fe.slip_regularisation;
      size  = scene.fe.coarse_size > 0 ? scene.fe.coarse_size : scene.grid.cell_size;
      unsigned on_base = 0;
      for (const auto &p : S.outline)
        on_base += std::abs(p[1] - y_seabed) < 1e-9 * (1 + std::abs(y_seabed));
      if (on_base < 2)
        fail("Bodies/" + S.name, "the soil's base must lie on the seabed's top face");
    }

    void make_mesh()
    {
      const auto & S   = scene.bodies[soil];
      BoundaryLoop loop;
      const double tol = 1e-9 * (1 + std::abs(y_seabed));
      for (std::size_t i = 0; i < S.outline.size(); ++i)
        {
          const auto &p = S.outline[i], &q = S.outline[(i + 1) % S.outline.size()];
          loop.points.push_back(p);
          loop.segment_ids.push_back(std::abs(p[1] - y_seabed) < tol && std::abs(q[1] - y_seabed) < tol ?
                                       boundary_id::bottom :
                                       boundary_id::top);
        }
      const double h = size;
      install_mesh(mesh_loops({loop}, [h](double, double) { return h; }), material.density);
    }

    /// A new mesh: the triangulation, dofs, sparsity, the base vertices
    /// (those on the seabed plane), the cell mass matrices with density
    /// @p rho and the gravity load.
    void install_mesh(const PlanarMesh &m, const double rho)
    {
      dof.clear();
      make_triangulation(m, tria);
      dof.distribute_dofs(fe);
      const auto n = dof.n_dofs();
      component.assign(n, 0);
      partner.assign(n, 0);
      std::vector<types::global_dof_index> local(fe.n_dofs_per_cell());
      for (const auto &cell : dof.active_cell_iterators())
        {
          cell->get_dof_indices(local);
          for (unsigned i = 0; i < local.size(); ++i)
            {
              const auto ci = fe.system_to_component_index(i);
              component[local[i]] = ci.first;
              for (unsigned j = 0; j < local.size(); ++j)
                {
                  const auto cj = fe.system_to_component_index(j);
                  if (cj.second == ci.second && cj.first != ci.first)
                    partner[local[i]] = local[j];
                }
            }
        }
      DynamicSparsityPattern dsp(n);
      DoFTools::make_sparsity_pattern(dof, dsp);
      pattern.copy_from(dsp);
      matrix.reinit(pattern);
      for (Vector<double> *x : {&du, &v, &a, &u, &rhs, &f_internal, &f_gravity, &f_friction, &target})
        x->reinit(n);
      f_gravity = 0;
      base_vertex.assign(tria.n_vertices(), false);
      for (unsigned i = 0; i < tria.n_vertices(); ++i)
        base_vertex[i] = std::abs(tria.get_vertices()[i][1] - y_seabed) < 1e-9 * (1 + std::abs(y_seabed));
      // consistent mass per cell: rho N_i N_j on the initial geometry. With
      // straight elements and a linear mapping the same integral on a
      // later geometry with rho A0 / A is the same number, so M is
      // constant (mass conserved cell by cell).
      QGaussSimplex<2> qm(3);
      FEValues<2>      fev(mapping, fe, qm, update_values | update_JxW_values);
      const unsigned   nd = fe.n_dofs_per_cell();
      cell_mass.assign(tria.n_active_cells(), FullMatrix<double>(nd, nd));
      for (const auto &cell : dof.active_cell_iterators())
        {
          fev.reinit(cell);
          cell->get_dof_indices(local);
          auto &Mc = cell_mass[cell->active_cell_index()];
          for (unsigned i = 0; i < nd; ++i)
            for (unsigned j = 0; j < nd; ++j)
              if (fe.system_to_component_index(i).first == fe.system_to_component_index(j).first)
                for (unsigned q = 0; q < qm.size(); ++q)
                  Mc(i, j) += rho * fev.shape_value(i, q) * fev.shape_value(j, q) * fev.JxW(q);
          for (unsigned i = 0; i < nd; ++i)
            for (unsigned j = 0; j < nd; ++j)
              f_gravity(local[i]) += Mc(i, j) * scene.gravity[fe.system_to_component_index(j).first];
        }
    }

    /// The base set from base_vertex: the y dofs of the base vertices and
    /// of the midside nodes of boundary edges between two of them, their
    /// prescribed increments (back onto the plane) and the tributary
    /// lengths of their x dofs on the current geometry.
    void update_base()
    {
      std::vector<bool> fixed(dof.n_dofs(), false);
      std::vector<double> w(dof.n_dofs(), 0);
      target = 0;
      std::vector<types::global_dof_index> face_dofs(fe.n_dofs_per_face());
      for (const auto &cell : dof.active_cell_iterators())
        for (const unsigned v0 : cell->vertex_indices())
          if (base_vertex[cell->vertex_index(v0)])
            {
              const auto dy = cell->vertex_dof_index(v0, 1);
              fixed[dy]     = true;
              target(dy)    = y_seabed - cell->vertex(v0)[1];
            }
      for (const auto &cell : dof.active_cell_iterators())
        for (const unsigned f : cell->face_indices())
          {
            const auto face = cell->face(f);
            if (!face->at_boundary() || !base_vertex[face->vertex_index(0)] ||
                !base_vertex[face->vertex_index(1)])
              continue;
            face->get_dof_indices(face_dofs);
            // face dofs: vertex 0 (x, y), vertex 1 (x, y), midside (x, y)
            fixed[face_dofs[5]] = true;
            target(face_dofs[5]) = y_seabed - 0.5 * (face->vertex(0)[1] + face->vertex(1)[1]);
            const double L = face->vertex(0).distance(face->vertex(1));
            w[face_dofs[0]] += L / 6;
            w[face_dofs[2]] += L / 6;
            w[face_dofs[4]] += 2 * L / 3;
          }
      constraints.clear();
      base_y.clear();
      friction_x.clear();
      friction_w.clear();
      for (types::global_dof_index i = 0; i < dof.n_dofs(); ++i)
        {
          if (fixed[i])
            {
              constraints.add_line(i);
              base_y.push_back(i);
            }
          if (w[i] > 0)
            {
              friction_x.push_back(i);
              friction_w.push_back(w[i]);
            }
        }
      constraints.close();
    }

    void initial_state()
    {
      const auto &S   = scene.bodies[soil];
      const auto &geo = scene.geostatic;
      const bool  geostatic =
        geo.enabled &&
        (geo.bodies.empty() || std::find(geo.bodies.begin(), geo.bodies.end(), S.name) != geo.bodies.end());
      FEValues<2> fev(mapping, fe, quadrature, update_quadrature_points);
      state.clear();
      for (const auto &cell : dof.active_cell_iterators())
        {
          fev.reinit(cell);
          for (unsigned q = 0; q < quadrature.size(); ++q)
            {
              const auto &x = fev.quadrature_point(q);
              std::array<double, n_state> s{};
              if (geostatic)
                {
                  // as MpmSolver::set_initial_stress: sigma_n along the
                  // surface's normal n = (-sin a, cos a), K0 sigma_n along
                  // t = (cos a, sin a) and out of plane
                  const double an = geo.surface_angle * M_PI / 180.;
                  const double ca = std::cos(an), sa = std::sin(an);
                  const double level =
                    std::isnan(S.geostatic_surface_level) ? geo.surface_level : S.geostatic_surface_level;
                  const double depth = std::max(0., (level + x[0] * std::tan(an) - x[1]) * ca);
                  const double sn = -geo.unit_weight * depth, st = geo.k0 * sn;
                  s[s_xx] = sn * sa * sa + st * ca * ca;
                  s[s_yy] = sn * ca * ca + st * sa * sa;
                  s[s_xy] = (st - sn) * ca * sa;
                  s[s_zz] = st;
                }
              else
                {
                  s[s_xx] = S.initial_stress[0];
                  s[s_yy] = S.initial_stress[1];
                  s[s_xy] = S.initial_stress[2];
                  s[s_zz] = S.initial_stress[3];
                }
              s[s_su0] = law.initial_strength(x[1]);
              state.push_back(s);
            }
        }
      trial = state;
      // initial velocity at the support points
      FunctionParser<2> vel(2);
      vel.initialize("x,y", S.initial_velocity[0] + ";" + S.initial_velocity[1],
                     {{"pi", 3.14159265358979323846}});
      std::vector<Point<2>> xs(dof.n_dofs());
      DoFTools::map_dofs_to_support_points(mapping, dof, xs);
      for (types::global_dof_index i = 0; i < dof.n_dofs(); ++i)
        v(i) = vel.value(xs[i], component[i]);
    }

    /// Friction on the base x dofs at the end-of-step velocity (Newmark:
    /// v = 2 du / dt - v_n); adds to rhs and, with a matrix, the tangent.
    void friction(const double dt, const bool with_matrix)
    {
      f_friction = 0;
      if (tau_max <= 0)
        return;
      for (std::size_t k = 0; k < friction_x.size(); ++k)
        {
          const auto   i   = friction_x[k];
          const double vs  = 2 / dt * du(i) - v(i);
          const double th  = std::tanh(vs / v_reg);
          const double lim = tau_max * friction_w[k];
          f_friction(i)    = -lim * th;
          rhs(i) += f_friction(i);
          // its derivative in the tangent (the Newton loop keeps a node
          // from jumping across the tanh's steep part, see run())
          if (with_matrix)
            matrix.add(i, i, lim / v_reg * (1 - th * th) * 2 / dt);
        }
    }

    /// rhs = f_gravity + f_friction - f_internal - M a_{n+1}(du) on the free
    /// dofs, the tangent K_t + 4 M / dt^2 (+ friction) with @p with_matrix;
    /// returns |rhs|.
    double assemble(const double dt, const bool with_matrix)
    {
      FEValues<2> fev(mapping, fe, quadrature, update_gradients | update_JxW_values);
      const FEValuesExtractors::Vector disp(0);
      const unsigned nd = fe.n_dofs_per_cell(), nq = quadrature.size();
      FullMatrix<double> cell_matrix(nd, nd);
      Vector<double>     cell_rhs(nd), cell_f(nd), acc(nd);
      std::vector<types::global_dof_index> local(nd);
      std::vector<Tensor<2, 2>>            grad(nq);
      std::vector<SymmetricTensor<2, 3>>   B(nd);
      if (with_matrix)
        matrix = 0;
      rhs        = 0;
      f_internal = 0;
      n_plastic  = 0;
      const double c0 = 4 / (dt * dt);
      const double G0 = material.shear_modulus, K0 = material.bulk_modulus();
      for (const auto &cell : dof.active_cell_iterators())
        {
          fev.reinit(cell);
          cell->get_dof_indices(local);
          fev[disp].get_function_gradients(du, grad);
          if (zero_strain)
            std::fill(grad.begin(), grad.end(), Tensor<2, 2>());
          cell_matrix = 0;
          cell_f      = 0;
          for (unsigned q = 0; q < nq; ++q)
            {
              const std::size_t k  = cell->active_cell_index() * nq + q;
              const auto &      s0 = state[k];
              auto &            st = trial[k];
              st                   = s0;
              const double scale = material.modulus_follows_strength && !elastic ? s0[s_su0] / law.s_um : 1.;
              const double G = G0 * scale, K = K0 * scale;
              const double su = strength(s0);
              // Jaumann rotation of the converged stress by the step's spin,
              // elastic trial, radial return (as RITSS)
              const auto inc = von_mises_increment(grad[q], s0[s_xx], s0[s_yy], s0[s_zz],
                                                   s0[s_xy], K, G, su);
              const auto &sigma   = inc.stress;
              const auto &D       = inc.tangent;
              n_plastic += inc.plastic;
              st[s_xx] = sigma[0][0];
              st[s_yy] = sigma[1][1];
              st[s_zz] = sigma[2][2];
              st[s_xy] = sigma[0][1];
              st[s_xi] = s0[s_xi] + inc.dxi;
              add_gauss_point(fev, q, sigma, D, with_matrix, B, cell_f, cell_matrix);
            }
          // inertia of the Newmark acceleration a = 4/dt^2 (du - dt v) - a_n
          const auto &Mc = cell_mass[cell->active_cell_index()];
          for (unsigned j = 0; j < nd; ++j)
            acc(j) = c0 * (du(local[j]) - dt * v(local[j])) - a(local[j]);
          for (unsigned i = 0; i < nd; ++i)
            {
              double inertia = 0, gravity = 0;
              for (unsigned j = 0; j < nd; ++j)
                {
                  inertia += Mc(i, j) * acc(j);
                  gravity += Mc(i, j) * scene.gravity[fe.system_to_component_index(j).first];
                }
              f_internal(local[i]) += cell_f(i);
              cell_rhs(i) = gravity - cell_f(i) - inertia;
              if (with_matrix)
                for (unsigned j = 0; j < nd; ++j)
                  cell_matrix(i, j) += c0 * Mc(i, j);
            }
          if (with_matrix)
            constraints.distribute_local_to_global(cell_matrix, cell_rhs, local, matrix, rhs);
          else
            constraints.distribute_local_to_global(cell_rhs, local, rhs);
        }
      friction(dt, with_matrix);
      return rhs.l2_norm();
    }

    /// Moves the vertices by du.
    void move_vertices()
    {
      std::vector<bool> moved(tria.n_vertices(), false);
      for (const auto &cell : dof.active_cell_iterators())
        for (const unsigned vv : cell->vertex_indices())
          if (!moved[cell->vertex_index(vv)])
            {
              moved[cell->vertex_index(vv)] = true;
              cell->vertex(vv) +=
                Point<2>(du(cell->vertex_dof_index(vv, 0)), du(cell->vertex_dof_index(vv, 1)));
            }
    }

    double min_quality() const
    {
      double q = 1;
      for (const auto &cell : tria.active_cell_iterators())
        {
          const auto a0 = cell->vertex(0), b0 = cell->vertex(1), c0 = cell->vertex(2);
          q = std::min(q, std::abs(triangle_quality({{a0[0], a0[1]}}, {{b0[0], b0[1]}}, {{c0[0], c0[1]}})));
        }
      return q;
    }

    /// 1/2 v^T M v, the momentum and mass per component.
    void totals(double &ke, double px[2], double &mass) const
    {
      ke = 0;
      px[0] = px[1] = 0;
      mass          = 0;
      const unsigned nd = fe.n_dofs_per_cell();
      std::vector<types::global_dof_index> local(nd);
      for (const auto &cell : dof.active_cell_iterators())
        {
          cell->get_dof_indices(local);
          const auto &Mc = cell_mass[cell->active_cell_index()];
          for (unsigned i = 0; i < nd; ++i)
            {
              const unsigned c = fe.system_to_component_index(i).first;
              for (unsigned j = 0; j < nd; ++j)
                {
                  ke += 0.5 * v(local[i]) * Mc(i, j) * v(local[j]);
                  px[c] += Mc(i, j) * v(local[j]);
                  if (c == 0)
                    mass += Mc(i, j);
                }
            }
        }
    }

    /// Re-meshes the deformed soil from its boundary (gmsh, uniform size)
    /// and maps the state: a new Gauss point takes the mean state of the
    /// old cell around it (an admissible stress: the yield surface is
    /// convex), a new node the old P2 fields u, v (and a, recomputed by
    /// the caller from M a = F) at its position. The density keeps the
    /// total mass. Returns the new minimum quality.
    double remesh()
    {
      const unsigned nq = quadrature.size(), nd = fe.n_dofs_per_cell();
      // the old mesh: cells' vertices (deal.II order), mean state, dof values
      struct OldCell
      {
        Point<2>                    x0, e1, e2; // x = x0 + xi e1 + eta e2
        std::array<double, n_state> mean{};
        std::vector<double>         u, v;
      };
      std::vector<OldCell> old;
      PlanarMesh           pm;
      for (const auto &p : tria.get_vertices())
        pm.points.push_back({{p[0], p[1]}});
      std::vector<types::global_dof_index> local(nd);
      double mass = 0;
      for (const auto &cell : dof.active_cell_iterators())
        {
          OldCell c;
          c.x0 = cell->vertex(0);
          c.e1 = Point<2>(cell->vertex(1) - cell->vertex(0));
          c.e2 = Point<2>(cell->vertex(2) - cell->vertex(0));
          for (unsigned q = 0; q < nq; ++q)
            for (unsigned k = 0; k < n_state; ++k)
              c.mean[k] += state[cell->active_cell_index() * nq + q][k] / nq;
          cell->get_dof_indices(local);
          for (unsigned i = 0; i < nd; ++i)
            {
              c.u.push_back(u(local[i]));
              c.v.push_back(v(local[i]));
            }
          old.push_back(std::move(c));
          const auto &Mc = cell_mass[cell->active_cell_index()];
          for (unsigned i = 0; i < nd; ++i)
            if (fe.system_to_component_index(i).first == 0)
              for (unsigned j = 0; j < nd; ++j)
                mass += Mc(i, j);
          std::array<unsigned, 3> t = {{cell->vertex_index(0), cell->vertex_index(1), cell->vertex_index(2)}};
          if (triangle_quality(pm.points[t[0]], pm.points[t[1]], pm.points[t[2]]) < 0)
            std::swap(t[1], t[2]);
          pm.triangles.push_back(t);
          for (const unsigned f : cell->face_indices())
            if (cell->face(f)->at_boundary())
              {
                pm.boundary_edges.push_back({{cell->face(f)->vertex_index(0), cell->face(f)->vertex_index(1)}});
                // a face on the seabed is bottom, any other top
                pm.boundary_ids.push_back(base_vertex[cell->face(f)->vertex_index(0)] &&
                                              base_vertex[cell->face(f)->vertex_index(1)] ?
                                            boundary_id::bottom :
                                            boundary_id::top);
              }
        }
      const double       h     = size;
      const SizeFunction sizef = [h](double, double) { return h; };
      auto               loops = boundary_loops(pm);
      for (auto &L : loops)
        L = coarsen_loop(L, sizef);
      const PlanarMesh fresh = mesh_loops(loops, sizef);
      double           area  = 0;
      for (const auto &t : fresh.triangles)
        {
          const auto &p0 = fresh.points[t[0]], &p1 = fresh.points[t[1]], &p2 = fresh.points[t[2]];
          area += 0.5 * std::abs((p1[0] - p0[0]) * (p2[1] - p0[1]) - (p2[0] - p0[0]) * (p1[1] - p0[1]));
        }
      install_mesh(fresh, mass / area);
      // the old cell around a point: bucket search, the best barycentric
      double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
      for (const auto &p : pm.points)
        {
          xmin = std::min(xmin, p[0]);
          xmax = std::max(xmax, p[0]);
          ymin = std::min(ymin, p[1]);
          ymax = std::max(ymax, p[1]);
        }
      const double   bucket = 2 * size;
      const unsigned nx = unsigned((xmax - xmin) / bucket) + 1, ny = unsigned((ymax - ymin) / bucket) + 1;
      std::vector<std::vector<unsigned>> buckets(nx * ny);
      for (unsigned t = 0; t < old.size(); ++t)
        {
          const auto  &c = old[t];
          const Point<2> p[3] = {c.x0, c.x0 + c.e1, c.x0 + c.e2};
          double bx0 = 1e300, by0 = 1e300, bx1 = -1e300, by1 = -1e300;
          for (const auto &q : p)
            {
              bx0 = std::min(bx0, q[0]);
              bx1 = std::max(bx1, q[0]);
              by0 = std::min(by0, q[1]);
              by1 = std::max(by1, q[1]);
            }
          for (unsigned i = unsigned((bx0 - xmin) / bucket); i <= std::min(nx - 1, unsigned((bx1 - xmin) / bucket)); ++i)
            for (unsigned j = unsigned((by0 - ymin) / bucket); j <= std::min(ny - 1, unsigned((by1 - ymin) / bucket)); ++j)
              buckets[j * nx + i].push_back(t);
        }
      auto find = [&](const Point<2> &x, double &xi, double &eta) {
        const int i = std::clamp(int((x[0] - xmin) / bucket), 0, int(nx) - 1);
        const int j = std::clamp(int((x[1] - ymin) / bucket), 0, int(ny) - 1);
        double    best = -1e300;
        unsigned  tb   = 0;
        for (int ring = 0; ring < 4 && best < -1e-9; ++ring)
          for (int ii = i - ring; ii <= i + ring; ++ii)
            for (int jj = j - ring; jj <= j + ring; ++jj)
              {
                if (ii < 0 || jj < 0 || ii >= int(nx) || jj >= int(ny))
                  continue;
                for (const unsigned t : buckets[jj * nx + ii])
                  {
                    const auto & c   = old[t];
                    const double det = c.e1[0] * c.e2[1] - c.e1[1] * c.e2[0];
                    const Tensor<1, 2> d = x - c.x0;
                    const double l1  = (d[0] * c.e2[1] - d[1] * c.e2[0]) / det;
                    const double l2  = (c.e1[0] * d[1] - c.e1[1] * d[0]) / det;
                    const double m   = std::min({1 - l1 - l2, l1, l2});
                    if (m > best)
                      {
                        best = m;
                        tb   = t;
                        xi   = l1;
                        eta  = l2;
                      }
                  }
              }
        // clamp to the triangle (a point just outside the old outline)
        xi  = std::max(0., xi);
        eta = std::max(0., eta);
        if (xi + eta > 1)
          {
            const double f = 1 / (xi + eta);
            xi *= f;
            eta *= f;
          }
        return tb;
      };
      FEValues<2> fev(mapping, fe, quadrature, update_quadrature_points);
      state.clear();
      for (const auto &cell : dof.active_cell_iterators())
        {
          fev.reinit(cell);
          for (unsigned q = 0; q < nq; ++q)
            {
              double xi = 0, eta = 0;
              state.push_back(old[find(fev.quadrature_point(q), xi, eta)].mean);
            }
        }
      trial = state;
      std::vector<Point<2>> xs(dof.n_dofs());
      DoFTools::map_dofs_to_support_points(mapping, dof, xs);
      for (types::global_dof_index k = 0; k < dof.n_dofs(); ++k)
        {
          double         xi = 0, eta = 0;
          const auto &   c  = old[find(xs[k], xi, eta)];
          const Point<2> pr(xi, eta);
          const unsigned comp = component[k];
          double         uu = 0, vv = 0;
          for (unsigned i = 0; i < nd; ++i)
            if (fe.system_to_component_index(i).first == comp)
              {
                const double N = fe.shape_value_component(i, pr, comp);
                uu += N * c.u[i];
                vv += N * c.v[i];
              }
          u(k) = uu;
          v(k) = vv;
        }
      update_base();
      for (const auto i : base_y)
        v(i) = 0;
      return min_quality();
    }

    void write_vtu(const std::string &file) const
    {
      const unsigned nq = quadrature.size(), nc = tria.n_active_cells();
      std::vector<Vector<double>> fields(6, Vector<double>(nc));
      const char *names[6] = {"sxx", "syy", "szz", "sxy", "su", "plastic_shear_strain"};
      for (unsigned c = 0; c < nc; ++c)
        for (unsigned q = 0; q < nq; ++q)
          {
            const auto &s = state[c * nq + q];
            for (unsigned k = 0; k < 4; ++k)
              fields[k][c] += s[k] / nq;
            fields[4][c] += (elastic ? 0. : strength(s)) / nq;
            fields[5][c] += s[s_xi] / nq;
          }
      DataOut<2> out;
      out.attach_dof_handler(dof);
      out.add_data_vector(v, std::vector<std::string>{"velocity", "velocity"},
                          DataOut<2>::type_dof_data,
                          std::vector<DataComponentInterpretation::DataComponentInterpretation>(
                            2, DataComponentInterpretation::component_is_part_of_vector));
      for (unsigned f = 0; f < fields.size(); ++f)
        out.add_data_vector(fields[f], names[f], DataOut<2>::type_cell_data);
      out.build_patches(mapping);
      std::ofstream os(file);
      out.write_vtu(os);
    }

    DynamicRunoutResult result;
  };

  DynamicRunoutSolver::DynamicRunoutSolver(const Scene &scene)
    : impl_(std::make_unique<Impl>(scene))
  {}

  DynamicRunoutSolver::~DynamicRunoutSolver() = default;

  const DynamicRunoutResult &DynamicRunoutSolver::result() const
  {
    return impl_->result;
  }

  int DynamicRunoutSolver::run()
  {
    using clock   = std::chrono::steady_clock;
    const auto t0 = clock::now();
    auto &     I  = *impl_;
    auto &     R  = I.result;
    const auto &scene = I.scene;
    const std::string dir = open_run_directory(scene.output.directory, scene.used_parameters);
    I.check_scene();
    I.make_mesh();
    I.update_base();
    I.initial_state();
    const double dt    = scene.fe.dynamic_time_step;
    const double t_end = scene.time.end_time;
    const auto & S     = scene.bodies[I.soil];
    std::cout << "geompm: scene '" << scene.name << "' (FE dynamic run-out, Newmark, P2 triangles), "
              << I.tria.n_active_cells() << " cells, " << I.dof.n_dofs() << " DoFs, element size "
              << I.size << " m, dt " << dt << " s, tau_max " << I.tau_max << " Pa, v_reg "
              << I.v_reg << " m/s\n"
              << "         output in " << dir << std::endl;

    LinearSolver linear(scene.fe.linear_solver, scene.fe.krylov_tolerance);
    // the acceleration of the current state, M a = f_gravity - f_internal +
    // friction(v) (at the start and after a re-mesh); leaves f_internal
    // and f_friction of that state
    auto solve_acceleration = [&]() {
      I.a = 0;
      // at du = dt v and a = 0 the inertia term 4/dt^2 (du - dt v) - a
      // vanishes and the friction sees v; the stress stays the converged one
      I.du.equ(dt, I.v);
      I.zero_strain = true;
      I.assemble(dt, false);
      I.zero_strain = false;
      Vector<double> r0 = I.rhs;
      // friction at v_0: assemble evaluated it at 2 du/dt - v = v_0
      // consistent mass with the base constraints
      I.matrix = 0;
      const unsigned nd = I.fe.n_dofs_per_cell();
      std::vector<types::global_dof_index> local(nd);
      Vector<double> dummy(nd);
      for (const auto &cell : I.dof.active_cell_iterators())
        {
          cell->get_dof_indices(local);
          I.constraints.distribute_local_to_global(I.cell_mass[cell->active_cell_index()], dummy, local,
                                                   I.matrix, I.rhs);
        }
      linear.factorise(I.matrix, I.dof);
      linear.solve(I.a, r0);
      I.constraints.distribute(I.a);
      I.du = 0;
    };
    solve_acceleration();

    const std::string b = S.name;
    std::vector<std::string> cols = {"time", "step", "dt", "newton_iterations", "plastic_points",
                                     "kinetic_energy", "internal_work", "gravity_work",
                                     "interface_dissipation", "energy_balance_error", "max_speed",
                                     "min_quality", "base_nodes", b + "_front", b + "_front_vel",
                                     b + "_front_node_vel", b + "_disp_x", b + "_disp_y",
                                     b + "_vel_x", b + "_vel_y"};
    SeriesWriter series;
    series.open(dir + "/series.csv", cols);
    std::vector<std::vector<double>> rows;
    double front0 = 0, last_front = 0, last_front_time = 0;
    double W_int = 0, W_grav = 0, D_fric = 0, worst_quality = 1, max_speed = 0;
    auto   front_of = [&](double &vx) {
      double   f  = -1e300;
      unsigned fv = 0;
      for (unsigned i = 0; i < I.tria.n_vertices(); ++i)
        if (I.tria.get_vertices()[i][0] > f)
          {
            f  = I.tria.get_vertices()[i][0];
            fv = i;
          }
      vx = 0;
      for (const auto &cell : I.dof.active_cell_iterators())
        for (const unsigned k : cell->vertex_indices())
          if (cell->vertex_index(k) == fv)
            vx = I.v(cell->vertex_dof_index(k, 0));
      return f;
    };
    auto nodal_max_speed = [&]() {
      double m = 0;
      for (types::global_dof_index i = 0; i < I.dof.n_dofs(); ++i)
        if (I.component[i] == 0)
          m = std::max(m, std::hypot(I.v(i), I.v(I.partner[i])));
      return m;
    };
    {
      double vx;
      front0 = last_front = front_of(vx);
    }
    double mass0 = 0;
    auto   write_row = [&](const double t, const unsigned step, const double h, const unsigned its) {
      double ke, p[2], mass;
      I.totals(ke, p, mass);
      mass0 = mass;
      double     vx;
      const double front = front_of(vx);
      const double fvel  = t > last_front_time ? (front - last_front) / (t - last_front_time) : vx;
      last_front         = front;
      last_front_time    = t;
      // mass-weighted mean displacement: 1^T M u / 1^T M 1 per component
      double ux = 0, uy = 0;
      {
        const unsigned nd = I.fe.n_dofs_per_cell();
        std::vector<types::global_dof_index> local(nd);
        for (const auto &cell : I.dof.active_cell_iterators())
          {
            cell->get_dof_indices(local);
            const auto &Mc = I.cell_mass[cell->active_cell_index()];
            for (unsigned i = 0; i < nd; ++i)
              for (unsigned j = 0; j < nd; ++j)
                (I.fe.system_to_component_index(i).first == 0 ? ux : uy) += Mc(i, j) * I.u(local[j]);
          }
      }
      const double err = W_grav > 0 ? (ke + W_int + D_fric - W_grav) / W_grav : 0.;
      max_speed        = nodal_max_speed();
      const double q   = I.min_quality();
      std::vector<double> row = {t, double(step), h, double(its), double(I.n_plastic), ke, W_int,
                                 W_grav, D_fric, err, max_speed, q, double(I.base_y.size()),
                                 front - front0, fvel, vx, ux / mass, uy / mass, p[0] / mass,
                                 p[1] / mass};
      series.write_row(row);
      rows.push_back(row);
      R.kinetic_energy       = ke;
      R.mean_velocity_x      = p[0] / mass;
      R.mean_displacement_x  = ux / mass;
      R.energy_balance_error = err;
      R.max_speed            = max_speed;
    };
    write_row(0, 0, 0, 0);

    const double series_dt   = scene.output.series_interval > 0 ? scene.output.series_interval : dt;
    double       next_row    = series_dt;
    double       t           = 0, h = dt, rest_start = -1;
    bool         at_rest     = false;
    unsigned     steps = 0, iterations = 0, cuts = 0, factorisations = 0;
    auto         last_progress = clock::now();
    Vector<double> delta(I.dof.n_dofs()), f_int_old = I.f_internal, f_fric_old(I.dof.n_dofs());
    // f_internal and f_friction of the state at t (the a_0 assembly left them)
    f_fric_old = I.f_friction;
    const double f_scale = std::max(I.f_gravity.l2_norm(), 1e-300);
    std::string  status = "completed", message;
    unsigned     n_remesh = 0;
    std::ofstream remeshes(dir + "/remeshes.csv");
    remeshes << "step,time,quality_before,quality_after,cells_after,kinetic_before,kinetic_after,"
                "momentum_x_before,momentum_x_after\n";
    while (t < t_end * (1 - 1e-12))
      {
        const double step_h = std::min(h, t_end - t);
        // predictor: du = dt v_n (a_{n+1} = -a_n): the acceleration of the
        // stiff modes (the P waves at nu = 0.49, omega dt >> 1) alternates
        // in sign from step to step under the average acceleration rule,
        // so a_{n+1} = a_n would be the worst guess for them
        I.du.equ(step_h, I.v);
        for (const auto i : I.base_y)
          I.du(i) = I.target(i);
        double   r_prev = 1e300, lambda = 1;
        unsigned backtracks = 0, its_done = 0;
        bool     converged = false;
        unsigned clipped = 0;
        for (unsigned its = 0; its < scene.fe.max_iterations; ++its)
          {
            const double r = I.assemble(step_h, true);
            if (std::getenv("GEOMPM_FE_DEBUG"))
              std::cerr << "  t " << t << " h " << step_h << " iteration " << its << " |r| = " << r
                        << " |f_g| = " << f_scale << " plastic " << I.n_plastic << " clipped " << clipped
                        << std::endl;
            if (!std::isfinite(r))
              break;
            if (r <= scene.fe.newton_tolerance * std::max(f_scale, I.f_internal.l2_norm()))
              {
                converged = true;
                its_done  = its + 1;
                break;
              }
            if (its > 0 && r > r_prev && backtracks < 4)
              {
                lambda *= 0.5;
                I.du.add(-lambda, delta);
                ++backtracks;
                continue;
              }
            const bool refactor = its <= 1 || r > 0.3 * r_prev || backtracks > 0;
            r_prev = r;
            lambda = 1;
            if (refactor)
              {
                linear.factorise(I.matrix, I.dof);
                ++factorisations;
              }
            linear.solve(delta, I.rhs);
            I.constraints.distribute(delta);
            I.du += delta;
            // a friction node whose slip velocity the step carries across
            // zero from one saturated side of the tanh to the other (where
            // its tangent is ~0) is put at stick (v = 0) instead; from
            // there the next step sees the steep part of the law (in the
            // first 8 steps only: later it could hold Newton in a cycle)
            for (const auto i : I.friction_x)
              if (its < 8)
                {
                  const double v_new = 2 / step_h * I.du(i) - I.v(i);
                  const double v_old = v_new - 2 / step_h * delta(i);
                  if (v_new * v_old < 0 && std::max(std::abs(v_new), std::abs(v_old)) > 2 * I.v_reg)
                    {
                      I.du(i) = 0.5 * step_h * I.v(i);
                      ++clipped;
                    }
                }
          }
        if (!converged)
          {
            ++cuts;
            h = 0.5 * step_h;
            if (h < dt / 64)
              {
                status = "unstable";
                std::ostringstream s;
                s << "step " << steps + 1 << " (t = " << t << "): Newton did not converge in "
                  << scene.fe.max_iterations << " iterations, even with the step cut to " << step_h;
                message = s.str();
                std::cerr << "geompm: " << message << std::endl;
                break;
              }
            continue;
          }
        // accept: Newmark update, energies, state, geometry
        ++steps;
        iterations += its_done;
        Vector<double> v_new(I.v.size()), a_new(I.a.size());
        for (types::global_dof_index i = 0; i < I.v.size(); ++i)
          {
            v_new(i) = 2 / step_h * I.du(i) - I.v(i);
            a_new(i) = 4 / (step_h * step_h) * (I.du(i) - step_h * I.v(i)) - I.a(i);
          }
        W_int += 0.5 * ((f_int_old * I.du) + (I.f_internal * I.du));
        D_fric -= 0.5 * ((f_fric_old * I.du) + (I.f_friction * I.du));
        W_grav += I.f_gravity * I.du;
        f_int_old  = I.f_internal;
        f_fric_old = I.f_friction;
        I.v        = v_new;
        I.a        = a_new;
        I.u += I.du;
        if (I.law.softening_length > 0) // regularised softening (theory 5.3)
          nonlocal_softening_update(I.mapping, I.dof, I.quadrature, I.state, I.trial, s_xi,
                                    I.law.softening_length, I.law.nonlocal_weight);
        I.state = I.trial;
        I.move_vertices();
        t += step_h;
        h = std::min(dt, 2 * step_h);
        // base nodes keep v_y = a_y = 0; a vertex that went below the
        // seabed joins the base (projected back onto it next step)
        for (const auto i : I.base_y)
          I.v(i) = I.a(i) = 0;
        bool grew = false;
        for (unsigned k = 0; k < I.tria.n_vertices(); ++k)
          if (!I.base_vertex[k] && I.tria.get_vertices()[k][1] < I.y_seabed - 1e-9)
            {
              I.base_vertex[k] = true;
              grew             = true;
            }
        I.update_base(); // tributary lengths on the new geometry (and the set)
        if (grew)
          for (const auto i : I.base_y)
            I.v(i) = I.a(i) = 0;
        const double q = I.min_quality();
        worst_quality  = std::min(worst_quality, q);
        if (t >= next_row * (1 - 1e-9) || t >= t_end * (1 - 1e-12))
          {
            write_row(t, steps, step_h, its_done);
            while (next_row <= t * (1 + 1e-9))
              next_row += series_dt;
            if (scene.time.stop_speed > 0)
              {
                // every node (or, with Stop measure = fronts, the front toe
                // between rows) slower than Stop speed
                const double speed =
                  scene.time.stop_on_fronts ? std::abs(rows.back()[14]) : max_speed;
                if (speed >= scene.time.stop_speed || (scene.time.stop_on_fronts && rows.size() < 3))
                  rest_start = -1;
                else if (rest_start < 0)
                  rest_start = t;
                if (rest_start >= 0 && t - rest_start >= scene.time.stop_duration)
                  {
                    at_rest = true;
                    message = std::string("at rest: ") +
                              (scene.time.stop_on_fronts ? "the front toe" : "every node") +
                              " slower than " + std::to_string(scene.time.stop_speed) +
                              " m/s since t = " + std::to_string(rest_start) + " s";
                    std::cout << "geompm: " << message << std::endl;
                    break;
                  }
              }
          }
        if (q < scene.fe.minimum_quality && scene.fe.remesh_interval > 0)
          {
            // re-mesh the deformed body (RITSS-like) and go on
            double ke0, p0[2], m0;
            I.totals(ke0, p0, m0);
            const double q_new = I.remesh();
            ++n_remesh;
            solve_acceleration();
            f_int_old  = I.f_internal;
            f_fric_old = I.f_friction;
            delta.reinit(I.dof.n_dofs());
            double ke1, p1[2], m1;
            I.totals(ke1, p1, m1);
            I.remap_kinetic_change += ke1 - ke0;
            remeshes << steps << ',' << t << ',' << q << ',' << q_new << ',' << I.tria.n_active_cells()
                     << ',' << ke0 << ',' << ke1 << ',' << p0[0] << ',' << p1[0] << '\n';
            remeshes.flush();
            worst_quality = std::min(worst_quality, q_new);
            if (q_new >= scene.fe.minimum_quality)
              continue;
          }
        if (q < scene.fe.minimum_quality)
          {
            status = "mesh_degraded";
            std::ostringstream s;
            s << "step " << steps << " (t = " << t << "): an element's quality fell to " << q
              << ", below FE/Minimum quality = " << scene.fe.minimum_quality
              << (scene.fe.remesh_interval > 0 ? " and a re-mesh did not restore it" :
                                                 " (FE/Remesh interval = 0: no re-meshing)");
            message = s.str();
            std::cerr << "geompm: " << message << std::endl;
            if (rows.empty() || rows.back()[0] != t)
              write_row(t, steps, step_h, its_done);
            break;
          }
        if (scene.output.progress_interval > 0 &&
            std::chrono::duration<double>(clock::now() - last_progress).count() >=
              scene.output.progress_interval)
          {
            last_progress = clock::now();
            std::cout << "  t = " << t << " / " << t_end << "  step " << steps << "  Newton "
                      << its_done << "  front " << rows.back()[13] << " m  max speed "
                      << rows.back()[10] << " m/s  quality " << q << std::endl;
          }
      }
    if (rows.back()[0] != t)
      write_row(t, steps, h, 0);
    I.write_vtu(dir + "/fe_final.vtu");
    const double wall = std::chrono::duration<double>(clock::now() - t0).count();

    R.status      = status;
    R.message     = message;
    R.steps       = steps;
    R.newton_iterations = iterations;
    R.cuts        = cuts;
    R.time        = t;
    R.min_quality = worst_quality;
    R.runout      = rows.back()[13];
    R.front_velocity_peak = 0;
    for (const auto &row : rows)
      if (row[14] > R.front_velocity_peak)
        {
          R.front_velocity_peak      = row[14];
          R.front_velocity_peak_time = row[0];
        }
    R.stop_time = at_rest ? rest_start : -1;

    IncrementLoop L;
    L.steps      = steps;
    L.cuts       = cuts;
    L.iterations = iterations;
    L.time       = t;
    L.status     = status;
    L.message    = message;
    JsonObject j = fe_summary(scene, L, wall, I.tria.n_active_cells(), I.dof.n_dofs());
    j.add("mode", "dynamic run-out (Newmark average acceleration)")
      .add("time_step", dt)
      .add("element_size", I.size)
      .add("slip_regularisation_velocity", I.v_reg)
      .add("tau_max", I.tau_max)
      .add("factorisations", factorisations)
      .add("worst_quality", worst_quality)
      .add("remeshes", n_remesh)
      .add("remesh_kinetic_energy_change", I.remap_kinetic_change)
      .add("element", "P2 triangle (FE_SimplexP(2)), 3-point Gauss; consistent mass "
                      "(QGaussSimplex(3)); re-meshing (gmsh) when the quality drops");
    JsonObject r;
    for (const auto &spec : scene.results)
      r.add(spec.name, named_result(spec, cols, rows));
    if (scene.time.stop_speed > 0)
      {
        if (at_rest)
          r.add("stop_time", rest_start);
        else
          r.add_null("stop_time");
      }
    r.add("final_kinetic_energy", R.kinetic_energy)
      .add("final_internal_work", W_int)
      .add("final_gravity_work", W_grav)
      .add("final_interface_dissipation", D_fric)
      .add("final_energy_balance_error", R.energy_balance_error)
      .add("final_mass", mass0);
    j.add("results", r);
    j.write(dir + "/summary.json");
    std::cout << "geompm: " << (at_rest ? "at rest" : status) << " after " << steps << " steps ("
              << cuts << " cut), " << iterations << " Newton iterations, t = " << t << " s, run-out "
              << R.runout << " m, peak front velocity " << R.front_velocity_peak << " m/s at "
              << R.front_velocity_peak_time << " s, worst quality " << worst_quality << ", wall "
              << wall << " s" << std::endl;
    return status == "completed" ? 0 : 3;
  }
} // namespace geompm
