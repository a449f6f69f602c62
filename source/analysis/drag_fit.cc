#include <geompm/analysis/drag_fit.h>

#include <Eigen/Dense>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace geompm
{
  namespace
  {
    // least squares solution of A x = y (column-pivoting QR, rank-revealing)
    Eigen::VectorXd least_squares(const Eigen::MatrixXd &A, const Eigen::VectorXd &y)
    {
      const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
      if (qr.rank() < A.cols())
        throw std::runtime_error("drag fit: the runs do not determine the fit (rank " +
                                 std::to_string(qr.rank()) + " of " +
                                 std::to_string(A.cols()) + "); expected more distinct J");
      return qr.solve(y);
    }

    void check(const std::vector<double> &J, const std::vector<double> &q)
    {
      if (J.size() != q.size())
        throw std::runtime_error("drag fit: J and q differ in length");
      for (std::size_t i = 0; i < J.size(); ++i)
        if (!std::isfinite(J[i]) || !std::isfinite(q[i]))
          throw std::runtime_error("drag fit: run " + std::to_string(i) +
                                   " has a non-finite J or q");
    }
  } // namespace

  LinearDragFit fit_linear_drag(const std::vector<double> &J, const std::vector<double> &q,
                                const double j_min)
  {
    check(J, q);
    std::vector<std::size_t> use;
    for (std::size_t i = 0; i < J.size(); ++i)
      if (J[i] >= j_min)
        use.push_back(i);
    if (use.size() < 2)
      throw std::runtime_error("drag fit: fewer than 2 runs with J >= " + std::to_string(j_min));
    Eigen::MatrixXd A(use.size(), 2);
    Eigen::VectorXd y(use.size());
    for (std::size_t k = 0; k < use.size(); ++k)
      {
        A(k, 0) = 1;
        A(k, 1) = 0.5 * J[use[k]];
        y(k)    = q[use[k]];
      }
    const Eigen::VectorXd x = least_squares(A, y);
    LinearDragFit         f;
    f.Np  = x(0);
    f.Cd  = x(1);
    f.n   = use.size();
    f.rms = std::sqrt((A * x - y).squaredNorm() / use.size());
    return f;
  }

  double HyperbolicDragFit::operator()(const double J) const
  {
    return std::sqrt(std::max(0., a + b * J + c * J * J));
  }

  HyperbolicDragFit fit_hyperbolic_drag(const std::vector<double> &J,
                                        const std::vector<double> &q)
  {
    check(J, q);
    if (J.size() < 3)
      throw std::runtime_error("drag fit: the hyperbolic fit needs at least 3 runs");
    Eigen::MatrixXd A(J.size(), 3);
    Eigen::VectorXd y(J.size());
    for (std::size_t k = 0; k < J.size(); ++k)
      {
        A(k, 0) = 1;
        A(k, 1) = J[k];
        A(k, 2) = J[k] * J[k];
        y(k)    = q[k] * q[k];
      }
    const Eigen::VectorXd x = least_squares(A, y);
    HyperbolicDragFit     f;
    f.a      = x(0);
    f.b      = x(1);
    f.c      = x(2);
    f.n      = J.size();
    f.q0     = std::sqrt(std::max(0., f.a));
    f.Cd_inf = f.c > 0 ? 2 * std::sqrt(f.c) : std::nan("");
    f.Np_inf = f.c > 0 ? f.b / (2 * std::sqrt(f.c)) : std::nan("");
    double ss = 0;
    for (std::size_t k = 0; k < J.size(); ++k)
      ss += std::pow(f(J[k]) - q[k], 2);
    f.rms = std::sqrt(ss / J.size());
    return f;
  }

  std::string fit_drag_file(const std::string &csv_file, const double j_min,
                            const std::string &j_column, const std::string &q_column)
  {
    std::ifstream in(csv_file);
    if (!in)
      throw std::runtime_error("cannot read '" + csv_file + "'");
    std::string line;
    std::getline(in, line);
    std::vector<std::string> header;
    {
      std::stringstream ss(line);
      std::string       cell;
      while (std::getline(ss, cell, ','))
        header.push_back(cell);
    }
    int jc = -1, qc = -1;
    for (std::size_t i = 0; i < header.size(); ++i)
      {
        jc = header[i] == j_column ? int(i) : jc;
        qc = header[i] == q_column ? int(i) : qc;
      }
    if (jc < 0 || qc < 0)
      throw std::runtime_error("'" + csv_file + "' has no column '" +
                               (jc < 0 ? j_column : q_column) + "'; expected a header row " +
                               "naming '" + j_column + "' and '" + q_column + "'");
    std::vector<double> J, q;
    while (std::getline(in, line))
      {
        if (line.empty())
          continue;
        std::stringstream        ss(line);
        std::string              cell;
        std::vector<std::string> row;
        while (std::getline(ss, cell, ','))
          row.push_back(cell);
        if (int(row.size()) <= std::max(jc, qc))
          throw std::runtime_error("'" + csv_file + "': short row '" + line + "'");
        J.push_back(std::stod(row[jc]));
        q.push_back(std::stod(row[qc]));
      }
    const auto         lin = fit_linear_drag(J, q, j_min);
    const auto         hyp = fit_hyperbolic_drag(J, q);
    // JSON has no NaN: a value that does not exist (the hyperbola's
    // asymptote when c <= 0, i.e. q does not grow linearly at large J) is null
    const auto num = [](const double v) {
      std::ostringstream s;
      s << std::setprecision(10);
      if (std::isfinite(v))
        s << v;
      else
        s << "null";
      return s.str();
    };
    std::ostringstream o;
    o << "{\n  \"runs\": " << J.size() << ",\n  \"linear\": {\"J_min\": " << num(j_min)
      << ", \"runs\": " << lin.n << ", \"Np\": " << num(lin.Np) << ", \"Cd\": " << num(lin.Cd)
      << ", \"rms\": " << num(lin.rms) << "},\n  \"hyperbolic\": {\"a\": " << num(hyp.a)
      << ", \"b\": " << num(hyp.b) << ", \"c\": " << num(hyp.c) << ", \"q0\": " << num(hyp.q0)
      << ", \"Np_inf\": " << num(hyp.Np_inf) << ", \"Cd_inf\": " << num(hyp.Cd_inf)
      << ", \"rms\": " << num(hyp.rms) << "}\n}\n";
    return o.str();
  }
} // namespace geompm
