#include "skein/plant/random.hpp"

#include <cmath>

namespace skein::plant {

std::uint64_t Rng::next_u64() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double Rng::uniform() {
  // 53 random bits mapped to (0, 1).
  return (static_cast<double>(next_u64() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double r = std::sqrt(-2.0 * std::log(uniform()));
  const double th = 2.0 * M_PI * uniform();
  spare_ = r * std::sin(th);
  has_spare_ = true;
  return r * std::cos(th);
}

std::uint64_t stream_seed(std::uint64_t seed, int id, std::uint64_t which) {
  const std::uint64_t base = seed * 1000003ull + static_cast<std::uint64_t>(static_cast<std::int64_t>(id));
  if (which == 0) return base;
  Rng mix(base ^ (which * 0xD1B54A32D192ED03ull));
  return mix.next_u64();
}

}  // namespace skein::plant
