#include <geompm/io/output.h>

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkUnsignedIntArray.h>
#include <vtkUnsignedShortArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace geompm
{
  std::string open_run_directory(const std::string &dir, const std::string &used_parameters)
  {
    std::filesystem::create_directories(dir);
    std::ofstream(dir + "/parameters.prm") << used_parameters;
    return dir;
  }

  std::string json_escape(const std::string &s)
  {
    std::string o = "\"";
    for (const char c : s)
      switch (c)
        {
          case '"': o += "\\\""; break;
          case '\\': o += "\\\\"; break;
          case '\n': o += "\\n"; break;
          case '\t': o += "\\t"; break;
          default:
            if (static_cast<unsigned char>(c) < 0x20)
              o += ' ';
            else
              o += c;
        }
    return o + "\"";
  }

  JsonObject &JsonObject::add(const std::string &key, const double value)
  {
    std::ostringstream s;
    if (std::isfinite(value))
      s << std::setprecision(10) << value;
    else
      s << "null";
    entries_.emplace_back(key, s.str());
    nested_.push_back(false);
    return *this;
  }
  JsonObject &JsonObject::add(const std::string &key, const long value)
  {
    entries_.emplace_back(key, std::to_string(value));
    nested_.push_back(false);
    return *this;
  }
  JsonObject &JsonObject::add(const std::string &key, const bool value)
  {
    entries_.emplace_back(key, value ? "true" : "false");
    nested_.push_back(false);
    return *this;
  }
  JsonObject &JsonObject::add(const std::string &key, const std::string &value)
  {
    entries_.emplace_back(key, json_escape(value));
    nested_.push_back(false);
    return *this;
  }
  JsonObject &JsonObject::add(const std::string &key, const JsonObject &value)
  {
    entries_.emplace_back(key, value.str(1));
    nested_.push_back(true);
    return *this;
  }
  JsonObject &JsonObject::add_null(const std::string &key)
  {
    entries_.emplace_back(key, "null");
    nested_.push_back(false);
    return *this;
  }

  std::string JsonObject::str(const unsigned indent) const
  {
    const std::string pad(2 * (indent + 1), ' '), end(2 * indent, ' ');
    std::string       o = "{\n";
    for (std::size_t i = 0; i < entries_.size(); ++i)
      {
        std::string v = entries_[i].second;
        if (nested_[i]) // re-indent the nested object
          {
            std::string r;
            for (const char c : v)
              {
                r += c;
                if (c == '\n')
                  r += std::string(2 * indent, ' ');
              }
            v = r;
          }
        o += pad + json_escape(entries_[i].first) + ": " + v;
        o += (i + 1 < entries_.size() ? ",\n" : "\n");
      }
    return o + end + "}";
  }

  void JsonObject::write(const std::string &filename) const
  {
    std::ofstream f(filename);
    if (!f)
      throw std::runtime_error("cannot write " + filename);
    f << str() << "\n";
  }

  void SeriesWriter::open(const std::string &filename, const std::vector<std::string> &columns)
  {
    out_.open(filename);
    if (!out_)
      throw std::runtime_error("cannot write " + filename);
    for (std::size_t i = 0; i < columns.size(); ++i)
      out_ << columns[i] << (i + 1 < columns.size() ? "," : "\n");
    out_ << std::setprecision(12);
  }

  void SeriesWriter::write_row(const std::vector<double> &values)
  {
    for (std::size_t i = 0; i < values.size(); ++i)
      out_ << values[i] << (i + 1 < values.size() ? "," : "\n");
    out_.flush();
  }

  void PvdIndex::write(const std::string &filename) const
  {
    std::ofstream f(filename);
    f << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n"
         "  <Collection>\n";
    for (const auto &[t, file] : entries_)
      f << "    <DataSet timestep=\"" << std::setprecision(10) << t
        << "\" group=\"\" part=\"0\" file=\"" << file << "\"/>\n";
    f << "  </Collection>\n</VTKFile>\n";
  }

  void write_points_vtu(const std::string &filename, const PointStore &p,
                        const std::vector<double> *strength)
  {
    const vtkIdType  n = static_cast<vtkIdType>(p.size());
    vtkNew<vtkPoints> pts;
    pts->SetDataTypeToDouble();
    pts->SetNumberOfPoints(n);
    for (vtkIdType i = 0; i < n; ++i)
      pts->SetPoint(i, p.x[i], p.y[i], 0.);
    vtkNew<vtkUnstructuredGrid> grid;
    grid->SetPoints(pts);
    vtkNew<vtkCellArray> cells;
    cells->AllocateExact(n, n);
    for (vtkIdType i = 0; i < n; ++i)
      cells->InsertNextCell(1, &i);
    grid->SetCells(VTK_VERTEX, cells);

    auto vector_field = [&](const char *name, const std::vector<double> &a,
                            const std::vector<double> &b) {
      vtkNew<vtkDoubleArray> arr;
      arr->SetName(name);
      arr->SetNumberOfComponents(3);
      arr->SetNumberOfTuples(n);
      for (vtkIdType i = 0; i < n; ++i)
        arr->SetTuple3(i, a[i], b[i], 0.);
      grid->GetPointData()->AddArray(arr);
    };
    auto scalar_field = [&](const char *name, auto value) {
      vtkNew<vtkDoubleArray> arr;
      arr->SetName(name);
      arr->SetNumberOfTuples(n);
      for (vtkIdType i = 0; i < n; ++i)
        arr->SetValue(i, value(i));
      grid->GetPointData()->AddArray(arr);
    };
    vector_field("velocity", p.vx, p.vy);
    std::vector<double> ux(n), uy(n);
    for (vtkIdType i = 0; i < n; ++i)
      {
        ux[i] = p.x[i] - p.x0[i];
        uy[i] = p.y[i] - p.y0[i];
      }
    vector_field("displacement", ux, uy);
    scalar_field("stress_xx", [&](vtkIdType i) { return p.sxx[i]; });
    scalar_field("stress_yy", [&](vtkIdType i) { return p.syy[i]; });
    scalar_field("stress_xy", [&](vtkIdType i) { return p.sxy[i]; });
    scalar_field("stress_zz", [&](vtkIdType i) { return p.szz[i]; });
    scalar_field("mean_stress",
                 [&](vtkIdType i) { return (p.sxx[i] + p.syy[i] + p.szz[i]) / 3.; });
    scalar_field("mass", [&](vtkIdType i) { return p.mass[i]; });
    scalar_field("volume", [&](vtkIdType i) { return p.volume[i]; });
    if (!p.xi.empty())
      scalar_field("plastic_shear_strain", [&](vtkIdType i) { return p.xi[i]; });
    if (strength)
      scalar_field("strength", [&](vtkIdType i) { return (*strength)[i]; });
    vtkNew<vtkUnsignedShortArray> body;
    body->SetName("body");
    body->SetNumberOfTuples(n);
    for (vtkIdType i = 0; i < n; ++i)
      body->SetValue(i, p.body[i]);
    grid->GetPointData()->AddArray(body);
    vtkNew<vtkUnsignedIntArray> id;
    id->SetName("id");
    id->SetNumberOfTuples(n);
    for (vtkIdType i = 0; i < n; ++i)
      id->SetValue(i, p.id[i]);
    grid->GetPointData()->AddArray(id);

    vtkNew<vtkXMLUnstructuredGridWriter> writer;
    writer->SetFileName(filename.c_str());
    writer->SetInputData(grid);
    writer->SetDataModeToAppended();
    writer->EncodeAppendedDataOff();
    writer->SetCompressorTypeToZLib();
    if (writer->Write() != 1)
      throw std::runtime_error("cannot write " + filename);
  }

  void write_points_csv(const std::string &filename, const PointStore &p,
                        const std::vector<double> *strength,
                        const std::array<std::vector<double>, 2> *grid_velocity)
  {
    std::ofstream f(filename);
    if (!f)
      throw std::runtime_error("cannot write " + filename);
    f << "id,body,x0,y0,x,y,vx,vy,mass,volume,sxx,syy,sxy,szz,xi" << (strength ? ",su" : "")
      << (grid_velocity ? ",vgx,vgy\n" : "\n") << std::setprecision(15);
    for (std::size_t i = 0; i < p.size(); ++i)
      {
        f << p.id[i] << ',' << p.body[i] << ',' << p.x0[i] << ',' << p.y0[i] << ',' << p.x[i]
          << ',' << p.y[i] << ',' << p.vx[i] << ',' << p.vy[i] << ',' << p.mass[i] << ','
          << p.volume[i] << ',' << p.sxx[i] << ',' << p.syy[i] << ',' << p.sxy[i] << ','
          << p.szz[i] << ',' << (p.xi.empty() ? 0. : p.xi[i]);
        if (strength)
          f << ',' << (*strength)[i];
        if (grid_velocity)
          f << ',' << (*grid_velocity)[0][i] << ',' << (*grid_velocity)[1][i];
        f << '\n';
      }
  }
} // namespace geompm
