#include <geompm/material/constitutive.h>

namespace geompm
{
  MaterialLibrary::MaterialLibrary(const std::vector<MaterialSpec> &specs)
    : specs_(specs)
  {
    for (const auto &s : specs_)
      {
        elastic_.emplace_back(s);
        von_mises_.emplace_back(s);
      }
  }

  bool MaterialLibrary::any_history() const
  {
    for (unsigned i = 0; i < size(); ++i)
      if (has_history(i))
        return true;
    return false;
  }
} // namespace geompm
