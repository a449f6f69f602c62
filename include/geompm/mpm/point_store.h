#pragma once
// Material points as structure-of-arrays, sorted by cell every few steps
// (counting sort) so that a cell's points are contiguous in memory.

#include <cstdint>
#include <vector>

namespace geompm
{
  struct PointStore
  {
    // kinematics
    std::vector<double> x, y, vx, vy;
    std::vector<double> x0, y0; ///< initial position (displacement, depth)
    std::vector<double> mass, volume;
    // deformation gradient F (row-major)
    std::vector<double> f00, f01, f10, f11;
    // Cauchy stress, plane strain, tension positive
    std::vector<double> sxx, syy, sxy, szz;
    /// Accumulated equivalent plastic shear strain; allocated only when a
    /// material of the scene has plastic history.
    std::vector<double> xi;
    /// Strain-rate history of the strength law (SPEC 4), allocated only
    /// when a material of the scene has a rate law (enable_rate_history):
    /// rate_state holds per point the running sum of the window buffer
    /// (window averaging) or the averaged rate itself (exponential);
    /// rate_buffer holds rate_slots floats per point, the maximum shear
    /// strain increments of the last N_t steps (window averaging only),
    /// slot-major: slot i of point p is rate_buffer[i * size() + p], so a
    /// step (which writes one slot of every point) streams through memory.
    std::vector<double> rate_state;
    std::vector<float>  rate_buffer;
    unsigned            rate_slots   = 0;
    bool                rate_history = false;
    /// Point force (surcharge); allocated only when the scene has one.
    std::vector<double> fx, fy;
    std::vector<std::uint16_t> material, body;
    std::vector<std::uint32_t> id;
    std::vector<std::uint32_t> cell; ///< cell index at the last sort

    std::size_t size() const { return x.size(); }

    /// Reorder all arrays by @p order (new i <- old order[i]); points not in
    /// @p order are dropped. @p scratch is reused storage. The gathers run
    /// in parallel in the calling TBB task arena.
    void permute(const std::vector<std::uint32_t> &order, std::vector<double> &scratch);

    /// Bytes held by the point arrays (capacity).
    std::size_t memory_bytes() const;

    /// Allocate the (zero) rate history of all present points, and of the
    /// points added later: a double each, and @p slots floats each
    /// (0: no buffers).
    void enable_rate_history(unsigned slots);

    /// Add one point with zero state and F = I (and zero rate history; with
    /// rate buffers this re-lays the whole buffer: seed points before
    /// enable_rate_history).
    void push_back(double px, double py, double m, double v, unsigned mat, unsigned b,
                   bool with_history, bool with_force);
  };
} // namespace geompm
