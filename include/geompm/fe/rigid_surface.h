#pragma once
// Analytical rigid surfaces for the FE solver's node-to-surface contact
// (SPEC 5, issue 5): a circle, or a polygon (footing, wedge, any outline).
// Plain C++ (no deal.II), so unit tests and the mesher can use it.

#include <geompm/base/scene.h>

#include <array>
#include <limits>
#include <vector>

namespace geompm
{
  class RigidSurface
  {
  public:
    /// The surface of a rigid body of the scene. A half-circle is taken
    /// as its whole circle and the edges of an outline that lie on the
    /// plane x = @p symmetry_x (the half model's symmetry plane; NaN: none)
    /// are not contact surfaces, so a point near that plane finds the
    /// body's true face.
    static RigidSurface from_body(const BodySpec &body,
                                  double symmetry_x = std::numeric_limits<double>::quiet_NaN());

    /// Signed gap of the point (x, y) to the surface displaced by the
    /// body's displacement (dx, dy): positive outside the body, negative
    /// inside. @p normal gets the outward unit normal of the surface at
    /// the closest point.
    double gap(double x, double y, double normal[2]) const;

    bool is_circle() const { return circle_; }
    void set_displacement(const std::array<double, 2> &d) { displacement_ = d; }
    const std::array<double, 2> &displacement() const { return displacement_; }
    const std::array<double, 2> &center() const { return center_; }
    double radius() const { return radius_; }
    /// The body's outline at its initial position (the polygon; empty for a circle).
    const std::vector<std::array<double, 2>> &outline() const { return outline_; }

  private:
    bool                               circle_ = true;
    std::array<double, 2>              center_ = {{0, 0}};
    double                             radius_ = 0;
    std::vector<std::array<double, 2>> outline_;
    std::vector<bool>                  edge_active_; ///< edge i: outline_[i] -> outline_[i+1]
    std::array<double, 2>              displacement_ = {{0, 0}};
  };
} // namespace geompm
