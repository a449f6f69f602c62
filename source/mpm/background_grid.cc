#include <geompm/mpm/background_grid.h>

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_out.h>

#include <cmath>
#include <fstream>

namespace geompm
{
  struct BackgroundGrid::Impl
  {
    dealii::Triangulation<2> tria;
    dealii::FE_Q<2>          fe{1};
    dealii::DoFHandler<2>    dofs;
  };

  BackgroundGrid::BackgroundGrid(const GridSpec &spec)
    : spec_(spec)
  {}

  void BackgroundGrid::build() const
  {
    if (impl_)
      return;
    impl_ = std::make_unique<Impl>();
    const dealii::Point<2> p0(spec_.origin[0], spec_.origin[1]);
    const dealii::Point<2> p1(spec_.x_max(), spec_.y_max());
    // colorize: boundary ids 0 left, 1 right, 2 bottom, 3 top (= Face)
    dealii::GridGenerator::subdivided_hyper_rectangle(
      impl_->tria, {spec_.n_cells[0], spec_.n_cells[1]}, p0, p1, /*colorize=*/true);
    impl_->dofs.reinit(impl_->tria);
    impl_->dofs.distribute_dofs(impl_->fe);

    dof_to_node_.resize(impl_->dofs.n_dofs());
    for (const auto &cell : impl_->dofs.active_cell_iterators())
      for (const unsigned v : cell->vertex_indices())
        {
          const auto p = cell->vertex(v);
          dof_to_node_[cell->vertex_dof_index(v, 0)] = {
            {static_cast<unsigned>(std::lround((p[0] - spec_.origin[0]) / spec_.cell_size)),
             static_cast<unsigned>(std::lround((p[1] - spec_.origin[1]) / spec_.cell_size))}};
        }
  }

  BackgroundGrid::~BackgroundGrid() = default;

  const std::vector<std::array<unsigned, 2>> &BackgroundGrid::dof_to_node() const
  {
    build();
    return dof_to_node_;
  }

  int BackgroundGrid::boundary_id_at(const double x, const double y) const
  {
    build();
    const double tol = 1e-9 * spec_.cell_size;
    for (const auto &cell : impl_->tria.active_cell_iterators())
      for (const auto &face : cell->face_iterators())
        if (face->at_boundary() && face->center().distance(dealii::Point<2>(x, y)) < tol)
          return face->boundary_id();
    return -1;
  }

  void BackgroundGrid::write_vtu(const std::string &                     filename,
                                 const std::vector<std::string> &        names,
                                 const std::vector<std::vector<double>> &nodal_values) const
  {
    build();
    dealii::DataOut<2> out;
    out.attach_dof_handler(impl_->dofs);
    std::vector<dealii::Vector<double>> vectors(nodal_values.size());
    for (unsigned k = 0; k < nodal_values.size(); ++k)
      {
        vectors[k].reinit(nodal_values[k].size());
        for (unsigned i = 0; i < nodal_values[k].size(); ++i)
          vectors[k][i] = nodal_values[k][i];
        out.add_data_vector(vectors[k], names[k]);
      }
    out.build_patches();
    dealii::DataOutBase::VtkFlags flags;
    flags.compression_level = dealii::DataOutBase::VtkFlags::best_speed;
    out.set_flags(flags);
    std::ofstream f(filename);
    out.write_vtu(f);
  }
} // namespace geompm
