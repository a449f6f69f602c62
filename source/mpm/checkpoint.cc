// Checkpoint and restart of an MPM run (Output/Checkpoint interval,
// geompm --restart): the evolving state in one binary file, so that a run
// of many hours can be stopped and go on where it was. The restored run is
// the uninterrupted one to the last bit: everything a step reads from the
// steps before it is saved; what a step rebuilds (nodal arrays, scratch,
// the nodal arrays of fixed rigid bodies) is not.

#include <geompm/base/scene_reader.h>
#include <geompm/mpm/mpm_solver.h>

#include "solver_output.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <type_traits>

namespace geompm
{
  namespace
  {
    constexpr char          magic[8] = {'G', 'E', 'O', 'M', 'P', 'M', 'C', 'K'};
    constexpr std::uint32_t version  = 1;

    /// The stability guard: a restart may raise it or switch it off (0), so
    /// that a run it stopped can be followed past the event, but not lower
    /// it or switch it on, since a lower guard might have stopped the part
    /// already run. So the last guard of a run is the highest it ran under,
    /// and the run is the run under that guard from the start (what
    /// verification/run --resume relies on).
    constexpr char guard_entry[] = "MPM/Maximum speed";

    /// The entries of a parameter listing (ParameterHandler PRM format) as
    /// "Section/Entry = value", without those a restart may change: the
    /// end of the run, the threads and the output entries that do not
    /// change the state. The guard stays in the list; read_checkpoint
    /// compares it on its own.
    bool is_free_entry(const std::string &full_name)
    {
      static const std::vector<std::string> free_entries = {
        "Time/End time",          "Time/Maximum steps",        "MPM/Threads",
        "Output/Directory",       "Output/Progress interval",  "Output/Checkpoint interval",
        "Output/Write final points"};
      return std::find(free_entries.begin(), free_entries.end(), full_name) !=
             free_entries.end();
    }

    /// The guard's value in a list of state_parameters(), removed from it
    /// ("" where the list has none).
    std::string take_guard(std::vector<std::string> &entries)
    {
      const std::string prefix = std::string(guard_entry) + " = ";
      for (auto it = entries.begin(); it != entries.end(); ++it)
        if (it->rfind(prefix, 0) == 0)
          {
            const std::string value = it->substr(prefix.size());
            entries.erase(it);
            return value;
          }
      return "";
    }

    /// The entries of a parameter listing (ParameterHandler::PRM) that make
    /// the state, as "Section/Entry = value", the free entries left out;
    /// `at_default` (if given) receives the names of those at their default
    /// (the listing marks the others with "# default:").
    std::vector<std::string> state_parameters(const std::string &listing,
                                              std::set<std::string> *at_default = nullptr)
    {
      std::vector<std::string> path, entries;
      std::istringstream       in(listing);
      std::string              line;
      const auto trim = [](std::string s) {
        const auto a = s.find_first_not_of(" \t");
        const auto b = s.find_last_not_of(" \t");
        return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
      };
      while (std::getline(in, line))
        {
          line = trim(line);
          if (line.rfind("subsection ", 0) == 0)
            path.push_back(trim(line.substr(11)));
          else if (line == "end" && !path.empty())
            path.pop_back();
          else if (line.rfind("set ", 0) == 0)
            {
              std::string e = line.substr(4);
              const auto  c = e.find(" # default:");
              const bool  is_default = c == std::string::npos;
              if (!is_default)
                e = e.substr(0, c);
              const auto  eq   = e.find('=');
              std::string name = trim(e.substr(0, eq));
              std::string full;
              for (const auto &p : path)
                full += p + "/";
              full += name;
              if (is_free_entry(full))
                continue;
              if (at_default != nullptr && is_default)
                at_default->insert(full);
              entries.push_back(full + " = " +
                                (eq == std::string::npos ? std::string() : trim(e.substr(eq + 1))));
            }
        }
      return entries;
    }

    /// Both directions of the checkpoint share one list of fields
    /// (MpmSolver::checkpoint_state): the Writer writes what it is given,
    /// the Reader overwrites it; expect() writes a count, or reads one and
    /// refuses a file whose count differs from the scene's.
    class Writer
    {
    public:
      static constexpr bool reading = false;
      explicit Writer(const std::string &file)
        : out_(file, std::ios::binary)
        , file_(file)
      {
        if (!out_)
          throw std::runtime_error("cannot write the checkpoint " + file);
      }
      template <class T>
      void pod(T &v)
      {
        static_assert(std::is_trivially_copyable_v<T>);
        out_.write(reinterpret_cast<const char *>(&v), sizeof(T));
      }
      template <class T>
      void vec(std::vector<T> &v)
      {
        static_assert(std::is_trivially_copyable_v<T>);
        std::uint64_t n = v.size();
        pod(n);
        out_.write(reinterpret_cast<const char *>(v.data()), std::streamsize(n * sizeof(T)));
      }
      void str(std::string &s)
      {
        std::uint64_t n = s.size();
        pod(n);
        out_.write(s.data(), std::streamsize(n));
      }
      void expect(std::uint64_t n, const std::string &) { pod(n); }
      void close()
      {
        out_.close();
        if (!out_)
          throw std::runtime_error("cannot write the checkpoint " + file_);
      }

    private:
      std::ofstream out_;
      std::string   file_;
    };

    class Reader
    {
    public:
      static constexpr bool reading = true;
      explicit Reader(const std::string &file)
        : in_(file, std::ios::binary | std::ios::ate)
        , file_(file)
      {
        if (!in_)
          throw InputError("cannot read the checkpoint " + file +
                           "; expected the checkpoint.bin of an earlier run in the output "
                           "folder (Output/Checkpoint interval > 0, or a run stopped at "
                           "Time/Maximum steps with it)");
        size_ = static_cast<std::uint64_t>(in_.tellg());
        in_.seekg(0);
      }
      template <class T>
      void pod(T &v)
      {
        need(sizeof(T));
        in_.read(reinterpret_cast<char *>(&v), sizeof(T));
      }
      template <class T>
      void vec(std::vector<T> &v)
      {
        std::uint64_t n = 0;
        pod(n);
        need(n * sizeof(T));
        v.resize(n);
        in_.read(reinterpret_cast<char *>(v.data()), std::streamsize(n * sizeof(T)));
      }
      void str(std::string &s)
      {
        std::uint64_t n = 0;
        pod(n);
        need(n);
        s.resize(n);
        in_.read(s.data(), std::streamsize(n));
      }
      void expect(const std::uint64_t n, const std::string &what)
      {
        std::uint64_t got = 0;
        pod(got);
        if (got != n)
          fail("has " + std::to_string(got) + " " + what + "; expected " + std::to_string(n));
      }
      [[noreturn]] void fail(const std::string &why) const
      {
        throw InputError("the checkpoint " + file_ + " " + why);
      }

    private:
      void need(const std::uint64_t bytes)
      {
        const auto at = static_cast<std::uint64_t>(in_.tellg());
        if (!in_ || at + bytes > size_)
          fail("is cut short; expected a complete checkpoint.bin (the run may have been "
               "stopped while writing it: the previous one is replaced only when a new one "
               "is complete)");
      }
      std::ifstream in_;
      std::string   file_;
      std::uint64_t size_ = 0;
    };

    template <class IO>
    void points_io(IO &io, PointStore &points)
    {
      for (auto *v : {&points.x, &points.y, &points.vx, &points.vy, &points.x0, &points.y0,
                      &points.mass, &points.volume, &points.f00, &points.f01, &points.f10,
                      &points.f11, &points.sxx, &points.syy, &points.sxy, &points.szz, &points.xi,
                      &points.rate_state, &points.fx, &points.fy})
        io.vec(*v);
      io.vec(points.rate_buffer);
      io.pod(points.rate_slots);
      io.pod(points.rate_history);
      io.vec(points.material);
      io.vec(points.body);
      io.vec(points.id);
      io.vec(points.cell);
    }

    template <class IO>
    void size_io(IO &io, std::size_t &v)
    {
      std::uint64_t u = v;
      io.pod(u);
      v = static_cast<std::size_t>(u);
    }
  } // namespace

  template <class IO>
  void MpmSolver::checkpoint_state(IO &io)
  {
    // time, step and counters
    for (double *d :
         {&time_, &dt_, &plastic_work_, &gravity_work_, &external_work_, &initial_energy_,
          &max_signal_speed_, &max_motion_speed_, &point_updates_, &interface_dissipation_,
          &impact_dissipation_, &boundary_dissipation_, &transfer_dissipation_,
          &averaging_dissipation_, &feed_column_x_, &mass_in_, &mass_out_, &energy_in_,
          &energy_out_, &scene_.mpm.reference_velocity})
      io.pod(*d);
    io.pod(step_);
    io.pod(contact_nodes_);
    size_io(io, fastest_point_);
    size_io(io, retired_);
    io.pod(next_point_id_);
    io.pod(restarts_);
    for (bool *b : {&non_finite_, &points_lost_, &left_through_wall_})
      io.pod(*b);
    points_io(io, points_);
    // rigid bodies: their motion (the nodal arrays are rebuilt; a fixed
    // body's are mapped again at the next step)
    io.expect(rigid_.size(), "rigid bodies");
    for (auto &r : rigid_)
      {
        io.pod(r.v);
        io.pod(r.displacement);
        io.pod(r.impulse);
        io.pod(r.impulse_time);
        if (IO::reading)
          r.mapped = false;
      }
    io.vec(rigid_points_.x);
    io.vec(rigid_points_.y);
    io.vec(rigid_points_.mass);
    io.vec(rigid_points_.body);
    io.expect(rate_clock_.size(), "rate clocks");
    for (auto &c : rate_clock_)
      {
        io.expect(c.window, "steps in a rate window");
        io.pod(c.k);
        io.pod(c.head);
        io.pod(c.refresh);
        io.pod(c.sum_dt);
        io.vec(c.dt_ring);
      }
    // the output state of run(), when there is one (last in the file: a
    // solver stepped without run() writes and reads none)
    bool with_output = output_ != nullptr;
    io.pod(with_output);
    if (!with_output || !output_)
      return;
    auto &o = *output_;
    for (double *d : {&o.next_series, &o.next_snapshot, &o.last_series_time,
                      &o.last_snapshot_time, &o.last_front_time, &o.rest_start, &o.steady_start})
      io.pod(*d);
    io.pod(o.snapshot_count);
    io.pod(o.at_rest);
    io.pod(o.steady);
    size_io(io, o.window_first);
    std::size_t n_rows = o.rows.size();
    size_io(io, n_rows);
    o.rows.resize(n_rows);
    for (auto &row : o.rows)
      io.vec(row);
    io.vec(o.front0);
    io.vec(o.last_front);
    io.vec(o.mass_rows);
    for (auto *pvd : {&o.points_pvd, &o.grid_pvd})
      {
        auto        e = pvd->entries();
        std::size_t n = e.size();
        size_io(io, n);
        e.resize(n);
        for (auto &[t, name] : e)
          {
            io.pod(t);
            io.str(name);
          }
        pvd->assign(std::move(e));
      }
  }

  void MpmSolver::write_checkpoint(const std::string &file, const double wall_seconds,
                                   const double compute_seconds) const
  {
    const std::string part = file + ".part";
    {
      Writer w(part);
      for (char c : magic)
        w.pod(c);
      std::uint32_t v = version;
      w.pod(v);
      std::string params;
      for (const auto &e : state_parameters(scene_.used_parameters))
        params += e + "\n";
      w.str(params);
      unsigned threads = n_threads_;
      w.pod(threads);
      double wall = wall_seconds, compute = compute_seconds;
      w.pod(wall);
      w.pod(compute);
      // one list of fields with read_checkpoint; the Writer only reads them
      const_cast<MpmSolver &>(*this).checkpoint_state(w);
      w.close();
    }
    if (std::rename(part.c_str(), file.c_str()) != 0)
      throw std::runtime_error("cannot rename " + part + " to " + file);
  }

  void MpmSolver::read_checkpoint(const std::string &file)
  {
    Reader r(file);
    for (const char c : magic)
      {
        char got = 0;
        r.pod(got);
        if (got != c)
          r.fail("is not a geompm checkpoint");
      }
    std::uint32_t v = 0;
    r.pod(v);
    if (v != version)
      r.fail("has format " + std::to_string(v) + "; expected " + std::to_string(version) +
             " (written by another geompm version)");
    std::string params;
    r.str(params);
    {
      std::vector<std::string> saved;
      std::istringstream       in(params);
      for (std::string line; std::getline(in, line);)
        saved.push_back(line);
      std::set<std::string> at_default;
      auto now = state_parameters(scene_.used_parameters, &at_default);
      const std::string saved_guard = take_guard(saved);
      take_guard(now);
      // compared by name: an entry the code gained after the checkpoint was
      // written is accepted at its default (the state it describes did not
      // exist then); any other difference is refused
      const auto name_of = [](const std::string &e) { return e.substr(0, e.find(" = ")); };
      std::map<std::string, std::string> saved_by_name;
      for (const auto &e : saved)
        saved_by_name[name_of(e)] = e;
      const std::string expected =
        "; expected the same parameter file and -s overrides (only Time/End time, "
        "Time/Maximum steps, MPM/Threads, a raised MPM/Maximum speed and Output "
        "entries that do not change the state may differ)";
      std::vector<std::string> newer;
      for (const auto &e : now)
        {
          const auto it = saved_by_name.find(name_of(e));
          if (it == saved_by_name.end())
            {
              if (at_default.count(name_of(e)) == 0)
                r.fail("was written for other parameters: it has no entry " + name_of(e) +
                       " (written before the entry existed, i.e. at its default), the scene has '" +
                       e + "'" + expected);
              newer.push_back(name_of(e));
              continue;
            }
          if (it->second != e)
            r.fail("was written for other parameters: it has '" + it->second +
                   "', the scene has '" + e + "'" + expected);
          saved_by_name.erase(it);
        }
      if (!saved_by_name.empty())
        r.fail("was written for other parameters: it has '" + saved_by_name.begin()->second +
               "', the scene has no such entry (renamed or removed since)" + expected);
      for (const auto &name : newer)
        std::cout << "geompm: note: the checkpoint predates the entry " << name
                  << "; it goes on at that entry's default" << std::endl;
      const double old_guard = saved_guard.empty() ? 0. : std::stod(saved_guard);
      const double new_guard = scene_.mpm.maximum_speed;
      if (!(new_guard == old_guard || (old_guard > 0 && (new_guard == 0 || new_guard > old_guard))))
        {
          std::ostringstream scene_guard;
          scene_guard << new_guard;
          r.fail("was written under MPM/Maximum speed = " +
                 (saved_guard.empty() ? std::string("0") : saved_guard) +
                 (old_guard > 0 ? std::string("") : std::string(" (no guard)")) +
                 ", the scene has " + scene_guard.str() +
                 ": a restart may raise the stability guard or switch it off (0), not lower "
                 "it or switch it on, since that guard might have stopped the part already "
                 "run");
        }
    }
    unsigned threads = 0;
    r.pod(threads);
    r.pod(wall_before_);
    r.pod(compute_before_);
    checkpoint_state(r);
    ++restarts_;
    const std::size_t n = points_.size();
    for (const auto *a : {&points_.y, &points_.vx, &points_.vy, &points_.x0, &points_.y0,
                          &points_.mass, &points_.volume, &points_.sxx})
      if (a->size() != n)
        r.fail("holds point arrays of different lengths");
    if (points_.material.size() != n || points_.id.size() != n ||
        points_.rate_buffer.size() != n * std::size_t(points_.rate_slots))
      r.fail("holds point arrays of different lengths");
    if (threads != n_threads_)
      std::cout << "geompm: note: the checkpoint was written with " << threads
                << " thread(s), the run goes on with " << n_threads_
                << " (the sums over threads round differently)" << std::endl;
  }
} // namespace geompm
