#include <geompm/base/scene_reader.h>
#include <geompm/geometry/seeding.h>

#include <deal.II/base/function_parser.h>

#include <cmath>
#include <memory>

namespace geompm
{
  std::vector<SeededPoint> seed_body(const BodySpec &body, const GridSpec &grid,
                                     const std::string &parameter_file,
                                     const std::vector<const BodySpec *> &holes)
  {
    const double h   = grid.cell_size;
    const auto   bb  = body.bounding_box();
    const int    ppc = static_cast<int>(body.points_per_cell);
    const int    i0  = std::max(0, static_cast<int>(std::floor((bb[0] - grid.origin[0]) / h)));
    const int    j0  = std::max(0, static_cast<int>(std::floor((bb[1] - grid.origin[1]) / h)));
    const int    i1  = std::min<int>(grid.n_cells[0],
                                 static_cast<int>(std::ceil((bb[2] - grid.origin[0]) / h)));
    const int    j1  = std::min<int>(grid.n_cells[1],
                                 static_cast<int>(std::ceil((bb[3] - grid.origin[1]) / h)));

    dealii::FunctionParser<2> velocity(2);
    velocity.initialize("x,y", body.initial_velocity[0] + ";" + body.initial_velocity[1],
                        {{"pi", 3.14159265358979323846}});

    std::vector<SeededPoint> points;
    for (int j = j0; j < j1; ++j)
      for (int i = i0; i < i1; ++i)
        for (int b = 0; b < ppc; ++b)
          for (int a = 0; a < ppc; ++a)
            {
              const double x = grid.origin[0] + (i + (a + 0.5) / ppc) * h;
              const double y = grid.origin[1] + (j + (b + 0.5) / ppc) * h;
              if (!body.contains(x, y))
                continue;
              bool in_hole = false;
              for (const auto *h : holes)
                in_hole = in_hole || h->contains(x, y);
              if (in_hole)
                continue;
              const dealii::Point<2> p(x, y);
              const double           vx = velocity.value(p, 0), vy = velocity.value(p, 1);
              if (!std::isfinite(vx) || !std::isfinite(vy))
                throw InputError("error in " + parameter_file + ", entry 'Bodies/" + body.name +
                                 "/Initial velocity': not finite at (" + std::to_string(x) +
                                 ", " + std::to_string(y) + ")");
              points.push_back({x, y, vx, vy});
            }
    if (points.empty())
      throw InputError("error in " + parameter_file + ", entry 'Bodies/" + body.name +
                       "': the body holds no material point (smaller than a point spacing "
                       "of h/ppc = " + std::to_string(h / ppc) + " m?); expected a larger body");
    return points;
  }

  std::function<std::array<double, 2>(double)> rigid_body_velocity(const BodySpec &body)
  {
    auto f = std::make_shared<dealii::FunctionParser<1>>(2);
    f->initialize("t", body.velocity_function[0] + ";" + body.velocity_function[1],
                  {{"pi", 3.14159265358979323846}});
    return [f](const double t) {
      const dealii::Point<1> p(t);
      return std::array<double, 2>{{f->value(p, 0), f->value(p, 1)}};
    };
  }
} // namespace geompm
