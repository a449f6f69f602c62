#include <geompm/fe/rigid_surface.h>

#include <cmath>
#include <stdexcept>

namespace geompm
{
  RigidSurface RigidSurface::from_body(const BodySpec &body, const double symmetry_x)
  {
    RigidSurface s;
    if (body.outline.empty())
      {
        if (body.half == "top" || body.half == "bottom")
          throw std::invalid_argument("rigid half-circle '" + body.name +
                                      "': only Half = right or left (a symmetry plane "
                                      "through the centre) is supported by the FE");
        s.circle_ = true;
        s.center_ = body.center;
        s.radius_ = body.radius;
        return s;
      }
    s.circle_  = false;
    s.outline_ = body.outline;
    const std::size_t n = s.outline_.size();
    s.edge_active_.assign(n, true);
    if (std::isfinite(symmetry_x))
      {
        const auto   bb  = body.bounding_box();
        const double tol = 1e-9 * std::max(bb[2] - bb[0], bb[3] - bb[1]);
        for (std::size_t i = 0; i < n; ++i)
          {
            const auto &a = s.outline_[i], &b = s.outline_[(i + 1) % n];
            if (std::abs(a[0] - symmetry_x) < tol && std::abs(b[0] - symmetry_x) < tol)
              s.edge_active_[i] = false;
          }
      }
    return s;
  }

  double RigidSurface::gap(double x, double y, double normal[2]) const
  {
    x -= displacement_[0];
    y -= displacement_[1];
    if (circle_)
      {
        const double dx = x - center_[0], dy = y - center_[1], r = std::hypot(dx, dy);
        if (r == 0)
          {
            normal[0] = 0;
            normal[1] = 1;
            return -radius_;
          }
        normal[0] = dx / r;
        normal[1] = dy / r;
        return r - radius_;
      }
    // polygon: closest point over the active edges; inside by ray casting
    const std::size_t n = outline_.size();
    double            best = std::numeric_limits<double>::max(), cx = 0, cy = 0;
    for (std::size_t i = 0; i < n; ++i)
      {
        if (!edge_active_[i])
          continue;
        const auto & a = outline_[i], &b = outline_[(i + 1) % n];
        const double ex = b[0] - a[0], ey = b[1] - a[1], l2 = ex * ex + ey * ey;
        double       t  = l2 > 0 ? ((x - a[0]) * ex + (y - a[1]) * ey) / l2 : 0;
        t               = std::clamp(t, 0., 1.);
        const double px = a[0] + t * ex, py = a[1] + t * ey;
        const double d2 = (x - px) * (x - px) + (y - py) * (y - py);
        if (d2 < best)
          {
            best = d2;
            cx   = px;
            cy   = py;
          }
      }
    bool inside = false;
    for (std::size_t i = 0, j = n - 1; i < n; j = i++)
      {
        const auto &a = outline_[i], &b = outline_[j];
        if ((a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0])
          inside = !inside;
      }
    const double d = std::sqrt(best);
    if (d == 0)
      {
        // on the surface: the normal of the nearest active edge
        for (std::size_t i = 0; i < n; ++i)
          if (edge_active_[i])
            {
              const auto &a = outline_[i], &b = outline_[(i + 1) % n];
              const double ex = b[0] - a[0], ey = b[1] - a[1], l = std::hypot(ex, ey);
              // outward for a counter-clockwise outline: (ey, -ex)
              double area2 = 0;
              for (std::size_t k = 0; k < n; ++k)
                area2 += outline_[k][0] * outline_[(k + 1) % n][1] -
                         outline_[(k + 1) % n][0] * outline_[k][1];
              const double s = area2 > 0 ? 1 : -1;
              normal[0]      = s * ey / l;
              normal[1]      = -s * ex / l;
              const double tx = x - a[0], ty = y - a[1];
              if (std::abs(tx * ey - ty * ex) <= 1e-12 * l * l)
                return 0;
            }
        return 0;
      }
    const double sign = inside ? -1 : 1;
    normal[0]         = sign * (x - cx) / d;
    normal[1]         = sign * (y - cy) / d;
    return sign * d;
  }
} // namespace geompm
