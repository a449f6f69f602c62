#include <geompm/base/scene_reader.h>
#include <geompm/fe/dynamic_runout.h>
#include <geompm/fe/fe_solver.h>
#include <geompm/fe/increment_loop.h>
#include <geompm/fe/linear_solver.h>
#include <geompm/fe/return_mapping.h>
#include <geompm/fe/ritss_solver.h>
#include <geompm/geometry/seeding.h>
#include <geompm/io/output.h>
#include <geompm/io/results.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/vector.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <tuple>

namespace geompm
{
  using namespace dealii;

  struct FeSolver::Impl
  {
    Scene scene;
    int   soil = -1, footing = -1; // body indices
    double su = 0, K = 0, G = 0;

    Triangulation<2>   tria;
    FESystem<2>        fe{FE_SimplexP<2>(2), 2};
    MappingFE<2>       mapping{FE_SimplexP<2>(1)};
    Quadrature<2>      quadrature = three_point_rule();
    DoFHandler<2>      dof{tria};
    AffineConstraints<double> constraints; // homogeneous: Newton corrections
    std::vector<types::global_dof_index> footing_x, footing_y; // footing dofs
    std::vector<types::global_dof_index> fixed_dofs;
    SparsityPattern      pattern;
    SparseMatrix<double> matrix;
    Vector<double>       u, du, rhs, f_internal;
    std::vector<SymmetricTensor<2, 3>> stress, trial; // per quadrature point
    unsigned n_plastic = 0;
    double   theta_floor = 0; ///< tangent_floor() of the current increment

    explicit Impl(const Scene &s)
      : scene(s)
    {}

    [[noreturn]] void fail(const std::string &entry, const std::string &what) const
    {
      throw InputError("error in " + scene.parameter_file + ", entry '" + entry + "': " + what +
                       " (Solver = FE)");
    }

    void check_scene();
    void make_mesh_and_dofs();
    /// Assemble the tangent and rhs = -residual at u + du; returns
    /// |residual| over the free dofs, and fills f_internal (unconstrained).
    double assemble(bool with_matrix);
  };

  void FeSolver::Impl::check_scene()
  {
    // first version: one rectangular soil body and one rigid rectangle (a
    // footing) resting on its top face, driven by a velocity function
    std::tie(soil, footing) = soil_and_structure(
      scene, [this](const std::string &e, const std::string &w) { fail(e, w); });
    for (const int b : {soil, footing})
      if (scene.bodies[b].shape != "rectangle")
        fail("Bodies/" + scene.bodies[b].name + "/Shape",
             "'" + scene.bodies[b].shape + "': only rectangles so far");
    const auto &S = scene.bodies[soil], &F = scene.bodies[footing];
    const auto  sb = S.bounding_box(), fb = F.bounding_box();
    if (std::abs(fb[1] - sb[3]) > 1e-9 * (sb[3] - sb[1]))
      fail("Bodies/" + F.name + "/Rectangle", "the footing must rest on the soil's top face");
    const auto &m = scene.materials[S.material_index];
    if (m.type != MaterialType::von_mises)
      fail("Materials/" + m.name + "/Type", "expected von Mises");
    const auto law = m.strength_law();
    if (law.gradient != 0 || law.needs_rate_history() || law.needs_softening())
      fail("Materials/" + m.name, "strength laws (depth, rate, softening) are not in the FE yet");
    su = m.shear_strength;
    K  = m.bulk_modulus();
    G  = m.shear_modulus;
    if (scene.gravity[0] != 0 || scene.gravity[1] != 0 || scene.geostatic.enabled)
      fail("Loads/Gravity", "gravity and geostatic stress are not in the FE yet; expected none");
  }

  void FeSolver::Impl::make_mesh_and_dofs()
  {
    const auto & S  = scene.bodies[soil];
    const auto   sb = S.bounding_box();
    const double h  = scene.grid.cell_size; // the MPM's cell size as element size
    // element sizes along x and y: fine at the footing's edge on the soil
    // surface, growing geometrically to h (a tensor-product grading)
    const auto & F   = scene.bodies[footing];
    const auto   fb  = F.bounding_box();
    const double hf  = scene.fe.fine_size > 0 ? std::min(scene.fe.fine_size, h) : h;
    auto graded = [&](const double a, const double b, const double c) {
      // sizes from a to b, size hf at c, growing by the ratio away from it
      auto side = [&](double length) {
        std::vector<double> s;
        double size = hf;
        while (length > 1e-12 * (b - a))
          {
            const double take = std::min(size, length);
            s.push_back(take);
            length -= take;
            size = std::min(h, size * scene.fe.growth_ratio);
          }
        // a last sliver joins its neighbour
        if (s.size() > 1 && s.back() < 0.5 * s[s.size() - 2])
          {
            s[s.size() - 2] += s.back();
            s.pop_back();
          }
        return s;
      };
      std::vector<double> left = side(c - a), right = side(b - c);
      std::vector<double> all(left.rbegin(), left.rend());
      all.insert(all.end(), right.begin(), right.end());
      return all;
    };
    Triangulation<2> quads;
    GridGenerator::subdivided_hyper_rectangle(
      quads, {graded(sb[0], sb[2], std::clamp(fb[2], sb[0], sb[2])),
              graded(sb[1], sb[3], sb[3])},
      Point<2>(sb[0], sb[1]), Point<2>(sb[2], sb[3]));
    GridGenerator::convert_hypercube_to_simplex_mesh(quads, tria); // 8 triangles per quad
    dof.distribute_dofs(fe);

    // boundary conditions by position: the grid faces' types on the soil's
    // faces (fixed: both components, slip: the normal one, free: none), the
    // footing's dofs on the top face
    std::vector<Point<2>> x(dof.n_dofs());
    DoFTools::map_dofs_to_support_points(mapping, dof, x);
    std::vector<unsigned> component(dof.n_dofs());
    {
      std::vector<types::global_dof_index> local(fe.n_dofs_per_cell());
      for (const auto &cell : dof.active_cell_iterators())
        {
          cell->get_dof_indices(local);
          for (unsigned i = 0; i < local.size(); ++i)
            component[local[i]] = fe.system_to_component_index(i).first;
        }
    }
    const double tol = 1e-6 * hf;
    const auto & bc  = scene.grid.boundary;
    const bool   rough = [&] {
      for (const auto &c : scene.contacts)
        if (int(c.rigid_body) == footing)
          return c.law != TangentialLaw::smooth;
      return false;
    }();
    std::vector<bool> fixed(dof.n_dofs(), false);
    for (types::global_dof_index i = 0; i < dof.n_dofs(); ++i)
      {
        const double px = x[i][0], py = x[i][1];
        const unsigned c = component[i];
        auto face = [&](const BoundaryType t, const unsigned normal) {
          if (t == BoundaryType::fixed || (t == BoundaryType::slip && c == normal))
            fixed[i] = true;
        };
        if (std::abs(px - sb[0]) < tol)
          face(bc[0], 0);
        if (std::abs(px - sb[2]) < tol)
          face(bc[1], 0);
        if (std::abs(py - sb[1]) < tol)
          face(bc[2], 1);
        if (std::abs(py - sb[3]) < tol && px > fb[0] - tol && px < fb[2] + tol)
          {
            if (c == 1)
              footing_y.push_back(i);
            else if (rough)
              footing_x.push_back(i);
          }
      }
    for (const auto i : footing_y)
      fixed[i] = true;
    for (const auto i : footing_x)
      fixed[i] = true;
    make_linear_system(dof, fixed, fixed_dofs, constraints, pattern, matrix);
    u.reinit(dof.n_dofs());
    du.reinit(dof.n_dofs());
    rhs.reinit(dof.n_dofs());
    f_internal.reinit(dof.n_dofs());
    const std::size_t nq = tria.n_active_cells() * quadrature.size();
    stress.assign(nq, SymmetricTensor<2, 3>());
    trial.assign(nq, SymmetricTensor<2, 3>());
  }

  double FeSolver::Impl::assemble(const bool with_matrix)
  {
    FEValues<2> fev(mapping, fe, quadrature, update_gradients | update_JxW_values);
    const FEValuesExtractors::Vector disp(0);
    const unsigned nd = fe.n_dofs_per_cell(), nq = quadrature.size();
    FullMatrix<double> cell_matrix(nd, nd);
    Vector<double>     cell_rhs(nd), cell_f_internal(nd);
    std::vector<types::global_dof_index> local(nd);
    std::vector<SymmetricTensor<2, 2>>   deps(nq);
    std::vector<SymmetricTensor<2, 3>>   B(nd);
    if (with_matrix)
      matrix = 0;
    rhs       = 0;
    f_internal      = 0;
    n_plastic = 0;
    for (const auto &cell : dof.active_cell_iterators())
      {
        fev.reinit(cell);
        cell->get_dof_indices(local);
        fev[disp].get_function_symmetric_gradients(du, deps);
        cell_matrix = 0;
        cell_f_internal   = 0;
        for (unsigned q = 0; q < nq; ++q)
          {
            const std::size_t k = cell->active_cell_index() * nq + q;
            // trial stress of the increment from the converged one
            SymmetricTensor<4, 3> D;
            const SymmetricTensor<2, 3> de = embed(deps[q]);
            SymmetricTensor<2, 3> s = stress[k] + K * trace(de) * unit_symmetric_tensor<3>() +
                                      2 * G * deviator(de);
            n_plastic += von_mises_return(s, D, K, G, su, theta_floor);
            trial[k] = s;
            add_gauss_point(fev, q, s, D, with_matrix, B, cell_f_internal, cell_matrix);
          }
        for (unsigned i = 0; i < nd; ++i)
          {
            f_internal(local[i]) += cell_f_internal(i);
            cell_rhs(i) = -cell_f_internal(i);
          }
        if (with_matrix)
          constraints.distribute_local_to_global(cell_matrix, cell_rhs, local, matrix, rhs);
        else
          constraints.distribute_local_to_global(cell_rhs, local, rhs);
      }
    return rhs.l2_norm();
  }

  FeSolver::FeSolver(const Scene &scene)
    : impl_(std::make_unique<Impl>(scene))
  {}

  FeSolver::~FeSolver() = default;

  int FeSolver::run()
  {
    // a soil body under gravity on a rigid seabed (Contact normal 0, 1) and
    // no driven structure: the dynamic run-out mode (Newmark)
    if (is_dynamic_runout_scene(impl_->scene))
      return DynamicRunoutSolver(impl_->scene).run();
    // a rigid rectangle on the soil's top face: the footing solver on its
    // tensor mesh; any other structure: RITSS with contact
    for (const auto &b : impl_->scene.bodies)
      if (b.rigid && b.shape != "rectangle")
        return RitssSolver(impl_->scene).run();

    using clock   = std::chrono::steady_clock;
    const auto t0 = clock::now();
    auto &     I  = *impl_;
    const auto &scene = I.scene;
    const std::string dir = open_run_directory(scene.output.directory, scene.used_parameters);
    I.check_scene();
    I.make_mesh_and_dofs();
    const auto & F = scene.bodies[I.footing];
    const auto   velocity = rigid_body_velocity(F);
    const unsigned n_inc  = scene.fe.increments;
    const double   dt     = scene.time.end_time / n_inc;
    std::cout << "geompm: scene '" << scene.name << "' (FE, P2 triangles), "
              << I.tria.n_active_cells() << " cells, " << I.dof.n_dofs() << " DoFs, "
              << n_inc << " increments\n"
              << "         output in " << dir << std::endl;

    const std::string       b = F.name;
    std::vector<std::string> cols = {"time", "step", "newton_iterations", "plastic_points",
                                     b + "_disp_x", b + "_disp_y", b + "_Fx", b + "_Fy"};
    const bool normalised = F.normalising_strength > 0;
    if (normalised)
      for (const char *q : {"_Nx", "_Ny"})
        cols.push_back(b + q);
    SeriesWriter series;
    series.open(dir + "/series.csv", cols);
    std::vector<std::vector<double>> rows;
    auto write_row = [&](const double t, const unsigned step, const unsigned its,
                         const double ux, const double uy) {
      // the soil's force on the footing: minus the internal force at its dofs
      double fx = 0, fy = 0;
      for (const auto i : I.footing_x)
        fx -= I.f_internal(i);
      for (const auto i : I.footing_y)
        fy -= I.f_internal(i);
      std::vector<double> row = {t, double(step), double(its), double(I.n_plastic), ux, uy, fx, fy};
      if (normalised)
        {
          const double n = F.symmetry_factor / (F.normalising_strength * F.normalising_length);
          row.push_back(fx * n);
          row.push_back(fy * n);
        }
      series.write_row(row);
      rows.push_back(row);
    };
    write_row(0, 0, 0, 0, 0);

    LinearSolver linear(scene.fe.linear_solver, scene.fe.krylov_tolerance);
    double   ux = 0, uy = 0;
    auto last_progress = clock::now();
    // One increment from t to t + h: Newton from the last increment's
    // displacement increment (scaled) as predictor, with the prescribed
    // footing motion on its dofs; returns the iterations, or 0 when it did
    // not converge.
    Vector<double> last_du(I.dof.n_dofs()), delta(I.dof.n_dofs());
    double         last_h = 0;
    auto increment = [&](const double t, const double h, bool /*rescue: none here*/) -> unsigned {
      const auto   v  = velocity(t + 0.5 * h);
      const double dx = v[0] * h, dy = v[1] * h;
      I.theta_floor   = tangent_floor(h, dt);
      I.du = 0;
      if (last_h > 0)
        I.du.add(h / last_h, last_du);
      for (const auto i : I.fixed_dofs)
        I.du(i) = 0;
      for (const auto i : I.footing_x)
        I.du(i) = dx;
      for (const auto i : I.footing_y)
        I.du(i) = dy;
      for (unsigned its = 0; its < scene.fe.max_iterations; ++its)
        {
          const double r = I.assemble(true);
          if (std::getenv("GEOMPM_FE_DEBUG"))
            std::cerr << "  t " << t << " h " << h << " iteration " << its << " |r| = " << r
                      << " |f| = " << I.f_internal.l2_norm() << " plastic " << I.n_plastic
                      << std::endl;
          if (!std::isfinite(r))
            return 0;
          if (r <= scene.fe.newton_tolerance * std::max(I.f_internal.l2_norm(), 1e-300))
            return its + 1;
          try
            {
              linear.factorise(I.matrix, I.dof);
              linear.solve(delta, I.rhs);
            }
          catch (const SolverControl::NoConvergence &)
            {
              return 0; // GMRES (Linear solver = AMG) did not converge: cut
            }
          I.constraints.distribute(delta);
          I.du += delta;
        }
      return 0;
    };
    const double t_end = scene.time.end_time;
    const auto   loop  = run_increments(
      t_end, dt, scene.fe.max_iterations, increment,
      [&](const double t, const double h, const unsigned its, const IncrementLoop &L) {
        I.u += I.du;
        I.stress = I.trial;
        last_du  = I.du;
        last_h   = h;
        const auto v = velocity(t + 0.5 * h);
        ux += v[0] * h;
        uy += v[1] * h;
        write_row(t + h, L.steps, its, ux, uy);
        if (scene.output.progress_interval > 0 &&
            std::chrono::duration<double>(clock::now() - last_progress).count() >=
              scene.output.progress_interval)
          {
            last_progress = clock::now();
            std::cout << "  t = " << t + h << " / " << t_end << "  increment " << L.steps
                      << "  Newton " << its << "  plastic points " << I.n_plastic << std::endl;
          }
      });
    const double wall = std::chrono::duration<double>(clock::now() - t0).count();
    JsonObject   j    = fe_summary(scene, loop, wall, I.tria.n_active_cells(), I.dof.n_dofs());
    j.add("element", "P2 triangle (FE_SimplexP(2)), 3-point Gauss");
    JsonObject r;
    for (const auto &spec : scene.results)
      r.add(spec.name, named_result(spec, cols, rows));
    j.add("results", r);
    j.write(dir + "/summary.json");
    std::cout << "geompm: " << loop.status << " after " << loop.steps << " increments ("
              << loop.cuts << " cut), " << loop.iterations << " Newton iterations, wall " << wall
              << " s" << std::endl;
    return loop.status == "completed" ? 0 : 3;
  }
} // namespace geompm
