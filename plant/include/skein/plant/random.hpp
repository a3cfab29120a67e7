// The seeded random stream: a SplitMix64 generator with Box-Muller normals, written out so
// that the same seed gives the same numbers on every platform and standard library.
#pragma once

#include <cstdint>

namespace skein::plant {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next_u64();
  double uniform();  // (0, 1)
  double normal();   // N(0, 1)

 private:
  std::uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// Independent streams from one scenario seed: stream `which` of vehicle `id` (-1: shared
/// by the whole flight). The vehicle streams of `which` = 0 are the ones skein has always
/// used for gusts.
std::uint64_t stream_seed(std::uint64_t seed, int id, std::uint64_t which);

}  // namespace skein::plant
