#pragma once
// Named results (SPEC 6): a statistic of a series.csv column over the rows
// whose window column lies in [from, to].

#include <geompm/base/scene.h>

#include <string>
#include <vector>

namespace geompm
{
  /// mean | final | peak | min | std_over_mean of spec.column (times
  /// spec.scale); NaN if a column is missing or the window holds no row.
  double named_result(const ResultSpec &spec, const std::vector<std::string> &columns,
                      const std::vector<std::vector<double>> &rows);
} // namespace geompm
