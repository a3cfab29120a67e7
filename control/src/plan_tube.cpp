#include "skein/control/plan_tube.hpp"

#include <algorithm>
#include <cmath>

namespace skein {
namespace {
size_t steps_in(double s, double dt) { return std::max<size_t>(1, static_cast<size_t>(std::ceil(s / dt - 1e-9))); }
}  // namespace

PlanTube::PlanTube(const PlanTubeParams& p)
    : p_(p),
      errors_(steps_in(p.window_s, p.dt_s), 0.0),
      rates_(errors_.size(), 0.0),
      published_(steps_in(p.commit_s, p.dt_s)) {}

bool PlanTube::inside_commitments(double error_m) const {
  const size_t n = published_.size();
  for (size_t i = 1; i <= pub_filled_; ++i) {
    const Tube& t = published_[(pub_head_ + n - i) % n];
    if (t.holds() && error_m > t.at(static_cast<double>(i) * p_.dt_s)) return false;
  }
  return true;
}

Tube PlanTube::step(double error_m, double error_rate_mps, bool on_plan, double budget_m) {
  const bool holds = on_plan && inside_commitments(error_m);
  errors_[head_] = error_m;
  rates_[head_] = error_rate_mps;
  head_ = (head_ + 1) % errors_.size();
  filled_ = std::min(filled_ + 1, errors_.size());
  Tube t;
  if (holds) {
    const auto e = errors_.begin(), r = rates_.begin();
    const auto len = static_cast<std::ptrdiff_t>(filled_);
    const double measured = *std::max_element(e, e + len) + p_.margin_m;
    if (budget_m >= measured) {
      t.c_m = budget_m;  // a ceiling: no growth with age
    } else {
      t.c_m = measured;
      t.c_mps = *std::max_element(r, r + len) + p_.rate_margin_mps;
    }
  }
  published_[pub_head_] = t;
  pub_head_ = (pub_head_ + 1) % published_.size();
  pub_filled_ = std::min(pub_filled_ + 1, published_.size());
  last_ = t;
  return t;
}

}  // namespace skein
