#include <geompm/mpm/point_store.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <type_traits>

namespace geompm
{
  namespace
  {
    /// out[i] = in[order[i]], in parallel over i in the calling task
    /// arena (the solver's threads; one thread: serial).
    template <typename T>
    void parallel_gather(T *out, const T *in, const std::vector<std::uint32_t> &order)
    {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order.size(), 1 << 14),
                        [&](const tbb::blocked_range<std::size_t> &r) {
                          for (std::size_t i = r.begin(); i < r.end(); ++i)
                            out[i] = in[order[i]];
                        });
    }

    template <typename T, typename S>
    void gather(std::vector<T> &v, const std::vector<std::uint32_t> &order, std::vector<S> &tmp)
    {
      if (v.empty())
        return;
      if constexpr (std::is_same_v<T, S>)
        {
          tmp.resize(order.size());
          parallel_gather(tmp.data(), v.data(), order);
          v.swap(tmp);
        }
      else
        {
          std::vector<T> t(order.size());
          parallel_gather(t.data(), v.data(), order);
          v.swap(t);
        }
    }

    /// Gather of a slot-major buffer (slots rows of n_old values): new
    /// row i <- old row i gathered by @p order. Row i of the result starts
    /// at i * m <= i * n_old, so the rows are done in place in order with
    /// one row of scratch.
    template <typename T>
    void gather_rows(std::vector<T> &v, const unsigned slots,
                     const std::vector<std::uint32_t> &order, const std::size_t n_old)
    {
      if (v.empty() || slots == 0)
        return;
      const std::size_t m = order.size();
      std::vector<T>    tmp(m);
      for (std::size_t i = 0; i < slots; ++i)
        {
          const T *row = v.data() + i * n_old;
          parallel_gather(tmp.data(), row, order);
          std::copy(tmp.begin(), tmp.end(), v.begin() + i * m);
        }
      v.resize(slots * m);
    }
  } // namespace

  void PointStore::enable_rate_history(const unsigned slots)
  {
    rate_history = true;
    rate_slots   = slots;
    rate_state.assign(size(), 0.);
    rate_state.shrink_to_fit();
    rate_buffer.assign(size() * std::size_t(slots), 0.f);
    rate_buffer.shrink_to_fit();
  }

  void PointStore::permute(const std::vector<std::uint32_t> &order, std::vector<double> &scratch)
  {
    gather_rows(rate_buffer, rate_slots, order, size());
    for (auto *v : {&x, &y, &vx, &vy, &x0, &y0, &mass, &volume, &f00, &f01, &f10, &f11,
                    &sxx, &syy, &sxy, &szz, &xi, &rate_state, &fx, &fy})
      gather(*v, order, scratch);
    std::vector<std::uint32_t> t32;
    gather(id, order, t32);
    gather(cell, order, t32);
    std::vector<std::uint16_t> t16;
    gather(material, order, t16);
    gather(body, order, t16);
  }

  std::size_t PointStore::memory_bytes() const
  {
    std::size_t b = 0;
    for (const auto *v : {&x, &y, &vx, &vy, &x0, &y0, &mass, &volume, &f00, &f01, &f10, &f11,
                          &sxx, &syy, &sxy, &szz, &xi, &rate_state, &fx, &fy})
      b += v->capacity() * sizeof(double);
    b += rate_buffer.capacity() * sizeof(float);
    b += (id.capacity() + cell.capacity()) * sizeof(std::uint32_t);
    b += (material.capacity() + body.capacity()) * sizeof(std::uint16_t);
    return b;
  }

  void PointStore::push_back(const double px, const double py, const double m, const double v,
                             const unsigned mat, const unsigned b, const bool with_history,
                             const bool with_force)
  {
    id.push_back(static_cast<std::uint32_t>(x.size()));
    x.push_back(px);
    y.push_back(py);
    x0.push_back(px);
    y0.push_back(py);
    vx.push_back(0);
    vy.push_back(0);
    mass.push_back(m);
    volume.push_back(v);
    f00.push_back(1);
    f01.push_back(0);
    f10.push_back(0);
    f11.push_back(1);
    sxx.push_back(0);
    syy.push_back(0);
    sxy.push_back(0);
    szz.push_back(0);
    if (with_history)
      xi.push_back(0);
    if (rate_history)
      {
        rate_state.push_back(0);
        if (rate_slots > 0) // one more column in each slot row
          {
            const std::size_t  n = size() - 1;
            std::vector<float> b(std::size_t(rate_slots) * (n + 1), 0.f);
            for (std::size_t i = 0; i < rate_slots; ++i)
              std::copy(rate_buffer.begin() + i * n, rate_buffer.begin() + (i + 1) * n,
                        b.begin() + i * (n + 1));
            rate_buffer.swap(b);
          }
      }
    if (with_force)
      {
        fx.push_back(0);
        fy.push_back(0);
      }
    material.push_back(static_cast<std::uint16_t>(mat));
    body.push_back(static_cast<std::uint16_t>(b));
    cell.push_back(0);
  }
} // namespace geompm
