#include <geompm/material/constitutive.h>

#include <algorithm>

namespace geompm
{
  MaterialLibrary::MaterialLibrary(const std::vector<MaterialSpec> &specs)
    : specs_(specs)
  {
    for (const auto &s : specs_)
      {
        elastic_.emplace_back(s);
        von_mises_.emplace_back(s);
        strength_.push_back(s.strength_law());
      }
  }

  bool MaterialLibrary::any_variable_strength() const
  {
    for (unsigned i = 0; i < size(); ++i)
      if (variable_strength(i))
        return true;
    return false;
  }

  bool MaterialLibrary::any_rate_history() const
  {
    for (unsigned i = 0; i < size(); ++i)
      if (has_rate_history(i))
        return true;
    return false;
  }

  unsigned MaterialLibrary::rate_buffer_slots() const
  {
    unsigned n = 0;
    for (unsigned i = 0; i < size(); ++i)
      if (has_rate_history(i) && strength_[i].averaging == RateAveraging::window)
        n = std::max(n, strength_[i].window_steps);
    return n;
  }

  bool MaterialLibrary::any_history() const
  {
    for (unsigned i = 0; i < size(); ++i)
      if (has_history(i))
        return true;
    return false;
  }
} // namespace geompm
