#pragma once
// Output writers: series.csv, summary.json, VTU of points (VTK, binary,
// compressed) and the .pvd index for ParaView.

#include <geompm/mpm/point_store.h>

#include <fstream>
#include <string>
#include <array>
#include <utility>
#include <vector>

namespace geompm
{
  /// A JSON object built in insertion order (enough for summary.json).
  class JsonObject
  {
  public:
    JsonObject &add(const std::string &key, double value);
    JsonObject &add(const std::string &key, long value);
    JsonObject &add(const std::string &key, unsigned long value)
    {
      return add(key, static_cast<long>(value));
    }
    JsonObject &add(const std::string &key, int value) { return add(key, static_cast<long>(value)); }
    JsonObject &add(const std::string &key, unsigned value)
    {
      return add(key, static_cast<long>(value));
    }
    JsonObject &add(const std::string &key, bool value);
    JsonObject &add(const std::string &key, const std::string &value);
    JsonObject &add(const std::string &key, const char *value)
    {
      return add(key, std::string(value));
    }
    JsonObject &add(const std::string &key, const JsonObject &value);
    JsonObject &add_null(const std::string &key);
    std::string str(unsigned indent = 0) const;
    void        write(const std::string &filename) const;

  private:
    std::vector<std::pair<std::string, std::string>> entries_;
    std::vector<bool>                                 nested_;
  };

  std::string json_escape(const std::string &s);

  /// Creates a run's output folder @p dir (and its parents) and writes the
  /// parameters the run uses into dir/parameters.prm; returns @p dir.
  std::string open_run_directory(const std::string &dir, const std::string &used_parameters);

  /// series.csv: a header then one row per call.
  class SeriesWriter
  {
  public:
    void open(const std::string &filename, const std::vector<std::string> &columns);
    void write_row(const std::vector<double> &values);
    bool is_open() const { return out_.is_open(); }

  private:
    std::ofstream out_;
  };

  /// A ParaView collection: (time, file) pairs.
  class PvdIndex
  {
  public:
    void add(double time, const std::string &file) { entries_.emplace_back(time, file); }
    void write(const std::string &filename) const;
    bool empty() const { return entries_.empty(); }
    const std::vector<std::pair<double, std::string>> &entries() const { return entries_; }
    void assign(std::vector<std::pair<double, std::string>> e) { entries_ = std::move(e); }

  private:
    std::vector<std::pair<double, std::string>> entries_;
  };

  /// The points as VTK vertices with their fields (binary appended, zlib);
  /// with @p strength (one value per point) also the field "strength".
  void write_points_vtu(const std::string &filename, const PointStore &points,
                        const std::vector<double> *strength = nullptr);

  /// The points as CSV (id, body, x0, y0, x, y, vx, vy, mass, volume,
  /// sxx, syy, sxy, szz, xi), with @p strength a column su and
  /// @p grid_velocity columns vgx, vgy (the grid velocity at the point).
  void write_points_csv(const std::string &filename, const PointStore &points,
                        const std::vector<double> *strength = nullptr,
                        const std::array<std::vector<double>, 2> *grid_velocity = nullptr);
} // namespace geompm
