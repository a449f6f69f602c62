#include <geompm/base/scene.h>

#include <algorithm>
#include <limits>

namespace geompm
{
  std::array<double, 4> BodySpec::bounding_box() const
  {
    if (outline.empty())
      {
        std::array<double, 4> bb = {{center[0] - radius, center[1] - radius,
                                     center[0] + radius, center[1] + radius}};
        if (half == "right")
          bb[0] = center[0];
        else if (half == "left")
          bb[2] = center[0];
        else if (half == "top")
          bb[1] = center[1];
        else if (half == "bottom")
          bb[3] = center[1];
        return bb;
      }
    std::array<double, 4> bb = {{std::numeric_limits<double>::max(),
                                 std::numeric_limits<double>::max(),
                                 -std::numeric_limits<double>::max(),
                                 -std::numeric_limits<double>::max()}};
    for (const auto &p : outline)
      {
        bb[0] = std::min(bb[0], p[0]);
        bb[1] = std::min(bb[1], p[1]);
        bb[2] = std::max(bb[2], p[0]);
        bb[3] = std::max(bb[3], p[1]);
      }
    return bb;
  }

  bool BodySpec::contains(const double x, const double y) const
  {
    if (outline.empty())
      {
        if ((half == "right" && x < center[0]) || (half == "left" && x > center[0]) ||
            (half == "top" && y < center[1]) || (half == "bottom" && y > center[1]))
          return false;
        return (x - center[0]) * (x - center[0]) + (y - center[1]) * (y - center[1]) <
               radius * radius;
      }
    // Even-odd ray casting.
    bool inside = false;
    for (std::size_t i = 0, j = outline.size() - 1; i < outline.size(); j = i++)
      {
        const auto &a = outline[i], &b = outline[j];
        if ((a[1] > y) != (b[1] > y) &&
            x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0])
          inside = !inside;
      }
    return inside;
  }
} // namespace geompm
