#include <geompm/io/results.h>

#include <algorithm>
#include <cmath>

namespace geompm
{
  double named_result(const ResultSpec &spec, const std::vector<std::string> &columns,
                      const std::vector<std::vector<double>> &rows)
  {
    const auto find = [&](const std::string &name) -> int {
      const auto it = std::find(columns.begin(), columns.end(), name);
      return it == columns.end() ? -1 : int(it - columns.begin());
    };
    const int col = find(spec.column);
    const int win = spec.window_column.empty() ? -1 : find(spec.window_column);
    if (col < 0 || (!spec.window_column.empty() && win < 0))
      return std::nan("");
    std::vector<double> v, t;
    for (const auto &row : rows)
      if (win < 0 || (row[win] >= spec.window_from && row[win] <= spec.window_to))
        {
          v.push_back(spec.scale * row[col]);
          t.push_back(row[0]); // the time column
        }
    if (v.empty())
      return std::nan("");
    if (spec.kind == "peak_time")
      return t[std::max_element(v.begin(), v.end()) - v.begin()];
    if (spec.kind == "final")
      return v.back();
    if (spec.kind == "peak")
      return *std::max_element(v.begin(), v.end());
    if (spec.kind == "min")
      return *std::min_element(v.begin(), v.end());
    double mean = 0;
    for (double x : v)
      mean += x;
    mean /= v.size();
    if (spec.kind == "mean")
      return mean;
    double var = 0;
    for (double x : v)
      var += (x - mean) * (x - mean);
    return std::sqrt(var / v.size()) / std::abs(mean); // std_over_mean
  }
} // namespace geompm
