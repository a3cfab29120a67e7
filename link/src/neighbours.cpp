#include "skein/link/neighbours.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace skein {

namespace {
// Cell coordinates are offset into [0, 2^31) so that a key orders as (x, y).
constexpr std::int64_t kOffset = std::int64_t{1} << 30;
constexpr std::int64_t kMax = (std::int64_t{1} << 31) - 1;
}  // namespace

NeighbourGrid::NeighbourGrid(double cell_m) : cell_(cell_m) {
  if (!std::isfinite(cell_m) || cell_m <= 0) throw std::invalid_argument("NeighbourGrid: the cell size must be positive");
}

std::int64_t NeighbourGrid::coord(double v) const {
  // Far outside any flight (2^30 cells) everything shares the edge cell: still correct, slower.
  const double c = std::floor(v / cell_);
  return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::clamp(c, -1e15, 1e15)) + kOffset, 1, kMax - 1);
}

std::uint64_t NeighbourGrid::key(std::int64_t x, std::int64_t y) {
  return (static_cast<std::uint64_t>(x) << 32) | static_cast<std::uint64_t>(y);
}

void NeighbourGrid::build(const std::vector<Eigen::Vector3d>& p) {
  points_ = p;
  entries_.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    entries_[i] = Entry{key(coord(p[i].x()), coord(p[i].y())), static_cast<std::uint32_t>(i)};
  std::sort(entries_.begin(), entries_.end(),
            [](const Entry& a, const Entry& b) { return a.key != b.key ? a.key < b.key : a.index < b.index; });
}

std::vector<NeighbourGrid::Entry>::const_iterator NeighbourGrid::lower(std::uint64_t k) const {
  return std::lower_bound(entries_.begin(), entries_.end(), k, [](const Entry& e, std::uint64_t v) { return e.key < v; });
}

ClosestPair closest_pair(const std::vector<Eigen::Vector3d>& p, double guess_m) {
  ClosestPair best;
  if (p.size() < 2) return best;
  double h = std::isfinite(guess_m) && guess_m > 0 ? guess_m : 1.0;
  for (;;) {
    NeighbourGrid grid(h);
    grid.build(p);
    for (std::size_t i = 0; i < p.size(); ++i)
      grid.within(p[i], h, [&](std::size_t j) {
        if (j <= i) return;
        const double d = (p[i] - p[j]).norm();
        const int a = static_cast<int>(i), b = static_cast<int>(j);
        if (d < best.distance_m || (d == best.distance_m && (a < best.a || (a == best.a && b < best.b))))
          best = ClosestPair{d, a, b};
      });
    if (best.a >= 0 || !(h < 1e12)) return best;
    h *= 4.0;
  }
}

}  // namespace skein
