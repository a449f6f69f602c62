// Rigid bodies and the Geo-contact algorithm (SPEC 2, 3): Bardenhagen's
// friction contact with the penalty factor of the Geo-contact method and a
// maximum-shear-stress interface at the rigid body's boundary nodes.

#include <geompm/mpm/mpm_solver.h>
#include <geompm/mpm/shape_functions.h>

#include "threading.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace geompm
{
  double MpmSolver::max_wave_speed() const
  {
    double c = 0;
    for (unsigned m = 0; m < materials_.size(); ++m)
      if (materials_.spec(m).type != MaterialType::rigid)
        c = std::max(c, wave_speed_[m]);
    return c;
  }

  template <class Shape>
  void MpmSolver::rigid_points_to_grid()
  {
    for (auto &r : rigid_)
      {
        if (r.fixed && r.mapped)
          continue; // a body at rest keeps its mapping
        for (std::size_t i = r.lo; i <= r.hi && r.lo <= r.hi; ++i)
          {
            r.mass[i] = r.grad_x[i] = r.grad_y[i] = 0.;
            r.dist[i] = std::numeric_limits<double>::max();
          }
        r.lo = std::numeric_limits<std::size_t>::max();
        r.hi = 0;
      }
    const double  x0 = scene_.grid.origin[0], y0 = scene_.grid.origin[1];
    const double  h  = scene_.grid.cell_size;
    constexpr int S  = Shape::stencil;
    double        Sx[S], dSx[S], Sy[S], dSy[S];
    // A slip wall is a symmetry plane (a half model's axis): the rigid body
    // is mirrored in it, so that its mass, mass gradient (hence the contact
    // normal, tangential to the wall there) and nearest-point distance at
    // the wall nodes are those of the whole body. Without the image the
    // normal at the axis nodes tilts out of the model, the wall condition
    // then cancels part of the normal correction and soil creeps into the
    // body along the axis.
    const auto & bc = scene_.grid.boundary;
    const double x1 = x0 + nx_ * h, y1 = y0 + ny_ * h;
    const bool   mirror[4] = {bc[0] == BoundaryType::slip, bc[1] == BoundaryType::slip,
                              bc[2] == BoundaryType::slip, bc[3] == BoundaryType::slip};
    auto deposit = [&](RigidBody &r, const double px, const double py, const double m) {
      const int ix = Shape::weights((px - x0) * inv_h_, r.lp, Sx, dSx);
      const int iy = Shape::weights((py - y0) * inv_h_, r.lp, Sy, dSy);
      // nodes beyond the ghost layer (index -1 and n+1 are the last) are
      // skipped one by one: a mirror image half a cell outside still
      // touches the wall nodes
      const int i0 = std::max(0, -1 - ix), i1 = std::min(S, int(nx_) + 2 - ix);
      const int j0 = std::max(0, -1 - iy), j1 = std::min(S, int(ny_) + 2 - iy);
      if (i0 >= i1 || j0 >= j1)
        return;
      // A moving body is mapped only near the soil: geo_contact acts at the
      // nodes that carry both masses and reads nothing else, so a point
      // none of whose nodes carries soil changes nothing there and is
      // skipped (the T-bar's interior, ~90 % of its points at D/80). Every
      // node with soil gets the same sums, in the same order, as without
      // the skip. A fixed body is mapped once, in full, and kept.
      if (!r.fixed)
        {
          bool near_soil = false;
          for (unsigned f = 0; f < n_fields_ && !near_soil; ++f)
            for (int j = j0; j < j1 && !near_soil; ++j)
              {
                const double *row =
                  &nodes_[node_stride * (std::size_t(f) * nodes_per_field_ +
                                         std::size_t(iy + j + 1) * row_ + std::size_t(ix + 1))];
                for (int i = i0; i < i1; ++i)
                  near_soil = near_soil || row[node_stride * i] > tiny_mass_;
              }
          if (!near_soil)
            return;
        }
      for (int j = j0; j < j1; ++j)
        for (int i = i0; i < i1; ++i)
          {
            // a weight of round-off size (a point exactly at the edge of
            // its support: (1 + l_p) h from the node) must not make the
            // node a contact node: its tau_max h friction would act a cell
            // away from the body (strip footing B/20: N 5.14 or 5.27 with
            // the same formula compiled two ways)
            const double w = Sx[i] * Sy[j];
            if (w <= 1e-12)
              continue;
            const std::size_t node = std::size_t(iy + j + 1) * row_ + std::size_t(ix + i + 1);
            r.mass[node] += w * m;
            r.grad_x[node] += m * dSx[i] * Sy[j] * inv_h_;
            r.grad_y[node] += m * Sx[i] * dSy[j] * inv_h_;
            const double dx = x0 + (ix + i) * h - px, dy = y0 + (iy + j) * h - py;
            r.dist[node]    = std::min(r.dist[node], std::sqrt(dx * dx + dy * dy));
            r.lo            = std::min(r.lo, node);
            r.hi            = std::max(r.hi, node);
          }
    };
    const auto &P = rigid_points_;
    for (std::size_t p = 0; p < P.x.size(); ++p)
      {
        auto &r = rigid_[P.body[p]];
        if (r.fixed && r.mapped)
          continue;
        const double reach = (1. + r.lp) * h; // support of a point's weights
        const double x = P.x[p], y = P.y[p], m = P.mass[p];
        deposit(r, x, y, m);
        const bool mx = (mirror[0] && x - x0 < reach) || (mirror[1] && x1 - x < reach);
        const bool my = (mirror[2] && y - y0 < reach) || (mirror[3] && y1 - y < reach);
        const double xm = x - x0 < reach ? 2 * x0 - x : 2 * x1 - x;
        const double ym = y - y0 < reach ? 2 * y0 - y : 2 * y1 - y;
        if (mx)
          deposit(r, xm, y, m);
        if (my)
          deposit(r, x, ym, m);
        if (mx && my)
          deposit(r, xm, ym, m);
      }
    for (auto &r : rigid_)
      {
        if (r.lo > r.hi)
          r.lo = 1, r.hi = 0;
        r.mapped = true;
      }
  }

  template void MpmSolver::rigid_points_to_grid<GimpShape>();
  template void MpmSolver::rigid_points_to_grid<LinearShape>();

  void MpmSolver::geo_contact(const double dt, const unsigned slot)
  {
    // slot 3 (MUSL): the re-mapped velocity v~ that L is built from gets the
    // correction v* got, so that the soil's strain rate at a contact node
    // does not contain the approach into the body that the contact removed
    // from v* (without it the base of a slide compressed into the seabed
    // every step: energy balance error 97 % on runout_rotated). No impulse,
    // work or dissipation is counted twice.
    const bool remapped = slot == 3;
    const double h = scene_.grid.cell_size;
    // |grad m_r| below this fraction of rho_r h (its size at the surface is
    // ~rho_r h) marks a node deep inside a body: no usable normal there
    const double deep_gradient = 0.1;
    // tau_max = alpha s_u with the soil's operative strength at the node
    // when it varies (depth, rate, softening; SPEC 3, 4), or with its
    // initial s_u0(z) (initial, reference): summed by nodal_strength
    auto local_strength_of = [&](const ContactPairSpec &c) {
      const bool fixed_strength = c.interface_strength != InterfaceStrength::current;
      return c.law == TangentialLaw::maximum_shear && !(c.maximum_shear_stress > 0) &&
             variable_strength_[c.material] &&
             !(fixed_strength && materials_.strength(c.material).gradient == 0);
    };
    // interface_su_ holds one contact's sums at a time. The remap pass
    // (slot 3, MUSL) reuses the main pass's, its points have not moved
    // since, when only one contact sums them; with several, each later one
    // overwrote part of the earlier ones' node ranges, so each sums again.
    unsigned n_local_contacts = 0;
    for (const auto &R : rigid_)
      for (const auto &c : scene_.contacts)
        n_local_contacts += c.rigid_body == R.body && local_strength_of(c);
    for (auto &R : rigid_)
      {
        const auto & body      = scene_.bodies[R.body];
        const bool   prescribed = body.contact_normal[0] != 0 || body.contact_normal[1] != 0;
        const double full_mass = R.density * h * h; // interior node, unit thickness
        if (!remapped)
          R.impulse_time += dt;
        // set the soil's nodal velocity; its impulse j = m (v_c - v*) goes to
        // the rigid body (opposite sign) and the body's work j.v_R on the
        // soil to external_work. The nodal kinetic energy gains
        // j.(v_c + v_old)/2 of that work (v_old = p/m before this step's
        // forces, slots 3, 4); the rest, -j.((v_c + v_old)/2 - v_R), is lost
        // to the velocity jump at the contact: ~m |v_old - v_R|^2 / 2 when
        // the body hits soil at rest (an inelastic collision), ~0 when it
        // pushes soil that already moves with it. Its tangential share
        // (friction, tau_max) is interface_dissipation_, the rest
        // impact_dissipation_.
        auto correct = [&](double *n, const double new_x, const double new_y,
                           const double friction_dissipation) {
          if (remapped)
            {
              n[slot]     = new_x;
              n[slot + 1] = new_y;
              return;
            }
          const double jx = n[0] * (new_x - n[1]), jy = n[0] * (new_y - n[2]);
          R.impulse[0] -= jx;
          R.impulse[1] -= jy;
          external_work_ += jx * R.v[0] + jy * R.v[1];
          const double lost = -(jx * (0.5 * (new_x + n[3]) - R.v[0]) +
                                jy * (0.5 * (new_y + n[4]) - R.v[1]));
          interface_dissipation_ += friction_dissipation;
          impact_dissipation_ += lost - friction_dissipation;
          n[1] = new_x;
          n[2] = new_y;
        };
        for (const auto &c : scene_.contacts)
          {
            if (c.rigid_body != R.body)
              continue;
            // Interface strength = reference: s_u0 R(gamma_dot_ref), fixed
            const auto & law        = materials_.strength(c.material);
            const double ref_factor =
              c.interface_strength == InterfaceStrength::reference && law.needs_rate_history() ?
                law.rate_factor(law.reference_rate) : 1.;
            const double tau_uniform = c.maximum_shear_stress > 0 ?
                                         c.maximum_shear_stress :
                                         c.adhesion_factor * ref_factor *
                                           materials_.spec(c.material).shear_strength;
            const bool fixed_strength = c.interface_strength != InterfaceStrength::current;
            const bool local_strength = local_strength_of(c);
            if (local_strength && (!remapped || n_local_contacts > 1))
              nodal_strength(R, c.material, fixed_strength);
            const std::size_t offset = std::size_t(field_of_material_[c.material]) * nodes_per_field_;
            const double soil_full_mass =
              materials_.spec(c.material).density * scene_.mpm.density_scaling * h * h;
            for (std::size_t node = R.lo; node <= R.hi; ++node)
              {
                const double mr = R.mass[node];
                if (mr <= 0)
                  continue;
                double *     n  = &nodes_[node_stride * (offset + node)];
                const double ms = n[0];
                if (ms <= tiny_mass_)
                  continue;
                if (!remapped)
                  ++contact_nodes_;
                // normal out of the rigid body: prescribed, or from the mass
                // gradient. grad_x/y = sum m_p grad N_i(x_p) (gradient at the
                // point, as in the force transfer) points from the body
                // towards the node, i.e. out of the body; SPEC 3 writes
                // -grad m for the gradient taken at the node.
                double nx = body.contact_normal[0], ny = body.contact_normal[1];
                // relative velocity to the rigid body (its v is the centre of mass)
                const double vx = n[slot], vy = n[slot + 1];
                const double dvx = vx - R.v[0], dvy = vy - R.v[1];
                if (!prescribed)
                  {
                    const double g = std::hypot(R.grad_x[node], R.grad_y[node]);
                    // (or no gradient at all: the mid-plane of a body about
                    // a cell thick, where the two faces' gradients cancel
                    // to round-off and g / |g| would be noise or NaN)
                    if ((mr >= c.boundary_threshold * full_mass &&
                         g < deep_gradient * full_mass / h) ||
                        !(g > 1e-9 * full_mass / h))
                      {
                        // deep inside the body, where the mass field is flat
                        // and its gradient gives no normal: soil that got
                        // here moves with the body (no flow through it)
                        correct(n, R.v[0], R.v[1], 0.);
                        continue;
                      }
                    nx = R.grad_x[node] / g;
                    ny = R.grad_y[node] / g;
                  }
                const double dvn = dvx * nx + dvy * ny;
                if (dvn >= 0 && !c.no_separation)
                  continue; // separating freely
                // penalty factor (Geo-contact) at the rigid body's boundary
                // nodes, where its surface crosses the cells; interior nodes
                // take the full (Bardenhagen) correction, otherwise soil would
                // seep into the body (f_p ~ 0.3 there with 4 x 4 points, K = 6)
                const bool boundary_node = mr < c.boundary_threshold * full_mass;
                const double ratio = std::min(R.dist[node], h) / h;
                const double fp    = !(c.penalty && boundary_node) ? 1. :
                                     c.penalty_complement ? 1. - std::pow(ratio, c.penalty_power) :
                                                            std::pow(1. - ratio, c.penalty_power);
                const double cn = fp * dvn; // normal correction
                double       tx = dvx - dvn * nx, ty = dvy - dvn * ny;
                const double st = std::sqrt(tx * tx + ty * ty);
                double       reduce = 0; // reduction of the tangential slip speed
                if (st > 0)
                  {
                    if (c.law == TangentialLaw::coulomb)
                      reduce = std::min(st, c.friction_coefficient * std::abs(cn));
                    else if (c.law == TangentialLaw::maximum_shear &&
                             (boundary_node || c.shear_area == ShearArea::mass_gradient))
                      {
                        // interface area A_i = h (SPEC 3), or h times the soil's
                        // cover of the node (a node half under a block's end
                        // carries half), so that sum A_i = the contact length;
                        // or |grad m_r|/rho_r = |closed integral of N_i n ds| over
                        // the body's surface, whose sum over the nodes is the
                        // surface length whatever the surface's slope to the
                        // grid (every contact node, interior ones get ~0),
                        // times the soil's cover of the node's support outside
                        // the body, m_s / (rho_s (h^2 - m_r/rho_r))
                        const double area =
                          c.shear_area == ShearArea::mass_gradient ?
                            std::hypot(R.grad_x[node], R.grad_y[node]) * h * h / full_mass *
                              std::min(1., ms / (soil_full_mass *
                                                 std::max(1e-3, 1. - mr / full_mass))) :
                          c.shear_area == ShearArea::soil_cover ?
                            h * std::min(1., ms / (0.5 * soil_full_mass)) :
                                                   h;
                        const double tau_max =
                          local_strength && interface_weight_[node] > 0 ?
                            c.adhesion_factor * ref_factor * interface_su_[node] /
                              interface_weight_[node] :
                            tau_uniform;
                        reduce = std::min(ms * st / dt, tau_max * area) * dt / ms;
                      }
                  }
                const double wx = st > 0 ? tx / st : 0., wy = st > 0 ? ty / st : 0.;
                const double new_x = vx - cn * nx - reduce * wx;
                const double new_y = vy - cn * ny - reduce * wy;
                correct(n, new_x, new_y, ms * reduce * (st - 0.5 * reduce));
              }
          }
      }
  }

  void MpmSolver::nodal_strength(const RigidBody &R, const unsigned material,
                                 const bool initial)
  {
    // mass-weighted mean of the points' current (or initial) s_u at the nodes of the
    // body's range, with bilinear weights (a local average, not a transfer);
    // the threads add into private sums over the range, then into the
    // nodal arrays (one thread: directly, in point order)
    const std::size_t n = nodes_per_field_;
    if (interface_su_.size() != n)
      {
        interface_su_.assign(n, 0.);
        interface_weight_.assign(n, 0.);
      }
    if (R.lo > R.hi)
      return;
    for (std::size_t i = R.lo; i <= R.hi; ++i)
      interface_su_[i] = interface_weight_[i] = 0.;
    const std::size_t range = R.hi + 1 - R.lo;
    interface_thread_.resize(n_threads_);
    for (unsigned k = 1; k < n_threads_; ++k)
      interface_thread_[k].assign(2 * range, 0.);
    const auto & P   = points_;
    const auto & law = materials_.strength(material);
    const double x0 = scene_.grid.origin[0], y0 = scene_.grid.origin[1];
    mpm_threads::for_each_chunk(threads_->arena, n_threads_, P.size(), [&](unsigned k, std::size_t b,
                                                                         std::size_t e) {
      // chunk 0 adds into the nodal arrays (node i at i), the others into
      // their own sums over the range (node i at i - R.lo)
      double *su_sum = k == 0 ? interface_su_.data() : interface_thread_[k].data();
      double *w_sum  = k == 0 ? interface_weight_.data() : interface_thread_[k].data() + range;
      const std::size_t offset = k == 0 ? 0 : R.lo;
      for (std::size_t p = b; p < e; ++p)
        {
          if (P.material[p] != material)
            continue;
          const double rx = (P.x[p] - x0) * inv_h_, ry = (P.y[p] - y0) * inv_h_;
          const int    ix = int(std::floor(rx)), iy = int(std::floor(ry));
          if (ix < -1 || iy < -1 || ix + 1 > int(nx_) + 1 || iy + 1 > int(ny_) + 1)
            continue;
          const std::size_t base = std::size_t(iy + 1) * row_ + std::size_t(ix + 1);
          if (base + row_ + 1 < R.lo || base > R.hi)
            continue;
          const double fx = rx - ix, fy = ry - iy;
          const double su =
            initial ? law.initial_strength(P.y0[p]) :
                      current_strength(law, rate_clock_[material], P.y0[p], P.xi[p],
                                       P.rate_state.empty() ? 0. : P.rate_state[p]);
          const double w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
          const std::size_t node[4] = {base, base + 1, base + row_, base + row_ + 1};
          for (int q = 0; q < 4; ++q)
            if (node[q] >= R.lo && node[q] <= R.hi)
              {
                su_sum[node[q] - offset] += w[q] * P.mass[p] * su;
                w_sum[node[q] - offset] += w[q] * P.mass[p];
              }
        }
    });
    for (unsigned k = 1; k < n_threads_; ++k)
      {
        const double *own = interface_thread_[k].data();
        for (std::size_t i = 0; i < range; ++i)
          {
            interface_su_[R.lo + i] += own[i];
            interface_weight_[R.lo + i] += own[range + i];
          }
      }
  }

  void MpmSolver::move_rigid_bodies(const double dt)
  {
    for (auto &r : rigid_)
      {
        r.displacement[0] += dt * r.v[0];
        r.displacement[1] += dt * r.v[1];
      }
    auto &P = rigid_points_;
    for (std::size_t p = 0; p < P.x.size(); ++p)
      {
        const auto &v = rigid_[P.body[p]].v;
        P.x[p] += dt * v[0];
        P.y[p] += dt * v[1];
      }
  }

} // namespace geompm
