#include "skein/link/link_estimate.hpp"

#include <algorithm>
#include <cmath>

namespace skein {

bool LinkEstimate::observe(std::int64_t step, std::int64_t now_step, double dt_s) {
  if (step <= last_step) return false;
  last_step = step;
  const double x = static_cast<double>(now_step - step - 1) * dt_s;
  if (samples++ == 0) {
    mean_s = x;
    dev_s = std::abs(x) / 2.0;
  } else {
    dev_s += (std::abs(x - mean_s) - dev_s) / 4.0;
    mean_s += (x - mean_s) / 8.0;
  }
  return true;
}

double LinkEstimate::tolerance_s() const { return std::max(0.0, mean_s + 4.0 * dev_s); }

}  // namespace skein
