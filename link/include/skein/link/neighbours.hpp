// Who is near whom: a uniform grid over points in the world's horizontal plane, rebuilt
// from scratch each step (O(n log n)), queried by radius in O(what lies in the 3 x 3 cells
// around the query) instead of O(n).
//
//   cell(p) = (floor(p_x / c), floor(p_y / c)),  c the cell size, m
//   within(q, r): every point i with |p_i - q| <= r (3-D distance), for r <= c; the 3 x 3
//                 cells around cell(q) hold every such point, whatever its height.
//
// The points are visited in cell order, not by index: a caller whose result must not
// depend on the layout (a sum in floating point, a tie) sorts what it collects.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace skein {

class NeighbourGrid {
 public:
  /// cell_m: the cell size, at least the largest query radius (> 0, finite).
  explicit NeighbourGrid(double cell_m);
  double cell_m() const { return cell_; }

  /// Replaces the points (their indices are their positions in p).
  void build(const std::vector<Eigen::Vector3d>& p);
  std::size_t size() const { return points_.size(); }

  /// Calls f(i) for every point i within r (<= cell_m) of q, in cell order.
  template <class F>
  void within(const Eigen::Vector3d& q, double r, F&& f) const {
    const double r2 = r * r;
    const std::int64_t cx = coord(q.x()), cy = coord(q.y());
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      const std::uint64_t lo = key(cx + dx, cy - 1), hi = key(cx + dx, cy + 1);
      for (auto it = lower(lo); it != entries_.end() && it->key <= hi; ++it)
        if ((points_[it->index] - q).squaredNorm() <= r2) f(static_cast<std::size_t>(it->index));
    }
  }

 private:
  struct Entry {
    std::uint64_t key;
    std::uint32_t index;
  };
  std::int64_t coord(double v) const;
  /// Column-major in y: the three cells (x, y - 1 .. y + 1) are one run of keys.
  static std::uint64_t key(std::int64_t x, std::int64_t y);
  std::vector<Entry>::const_iterator lower(std::uint64_t k) const;
  double cell_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<Entry> entries_;  // sorted by key, then index
};

/// The closest pair of points (3-D distance), a < b indices into the points; the first
/// (a, b) in lexicographic order among pairs equally close, as a scan of every pair finds.
struct ClosestPair {
  double distance_m = std::numeric_limits<double>::infinity();
  int a = -1, b = -1;
};
/// By a grid whose cell starts at guess_m (the last answer is a good one) and grows
/// fourfold until a pair lies within it: O(n) for a swarm whose spacing is about the guess.
ClosestPair closest_pair(const std::vector<Eigen::Vector3d>& p, double guess_m);

}  // namespace skein
