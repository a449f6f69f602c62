#pragma once
// Material points of a body: ppc x ppc per grid cell at the sub-cell centres
// that lie inside the body's outline, with their initial velocity.

#include <geompm/base/scene.h>

#include <array>
#include <functional>
#include <vector>

namespace geompm
{
  struct SeededPoint
  {
    double x, y, vx, vy;
  };

  /// Seed @p body on @p grid; throws InputError (naming the body) if the
  /// body holds no point or its velocity expression cannot be evaluated.
  /// Points inside any of @p holes (the rigid bodies embedded in a soil
  /// body) are left out.
  std::vector<SeededPoint> seed_body(const BodySpec &body, const GridSpec &grid,
                                     const std::string &parameter_file,
                                     const std::vector<const BodySpec *> &holes = {});

  /// The velocity function v(t) of a rigid body.
  std::function<std::array<double, 2>(double)> rigid_body_velocity(const BodySpec &body);
} // namespace geompm
