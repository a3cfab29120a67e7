#include "skein/control/plan_tube.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace skein {

std::size_t steps_in(double s, double dt) {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(s / dt - 1e-9)));
}

void WindowMax::push(double v) {
  const std::size_t cap = ring_.size();
  // Drop what left the window at the front, then what the new value outranks at the back.
  while (size_ > 0 && ring_[head_].index + n_ <= pushed_) {
    head_ = (head_ + 1) % cap;
    --size_;
  }
  while (size_ > 0 && ring_[(head_ + size_ - 1) % cap].value <= v) --size_;
  ring_[(head_ + size_) % cap] = Entry{pushed_, v};
  ++size_;
  ++pushed_;
}

PlanTube::PlanTube(const PlanTubeParams& p)
    : p_(p),
      errors_(steps_in(p.window_s, p.dt_s)),
      rates_(steps_in(p.window_s, p.dt_s)),
      published_(steps_in(p.commit_s, p.dt_s)),
      least_(steps_in(p.commit_s, p.dt_s)),
      commit_steps_(steps_in(p.commit_s, p.dt_s)) {}

bool PlanTube::inside_commitments(double error_m) const {
  if (pub_filled_ == 0 || error_m <= -least_.max()) return true;  // inside the narrowest: inside all
  const size_t n = published_.size();
  for (size_t i = 1; i <= pub_filled_; ++i) {
    const Tube& t = published_[(pub_head_ + n - i) % n];
    if (t.holds() && error_m > t.at(static_cast<double>(i) * p_.dt_s)) return false;
  }
  return true;
}

Tube PlanTube::step(double error_m, double error_rate_mps, bool on_plan, double budget_m) {
  const bool holds = on_plan && inside_commitments(error_m);
  errors_.push(error_m);
  rates_.push(error_rate_mps);
  Tube t;
  if (holds) {
    const double measured = errors_.max() + p_.margin_m;
    if (budget_m >= measured) {
      t.c_m = budget_m;  // a ceiling: no growth with age
    } else {
      t.c_m = measured;
      t.c_mps = rates_.max() + p_.rate_margin_mps;
    }
  }
  published_[pub_head_] = t;
  pub_head_ = (pub_head_ + 1) % published_.size();
  pub_filled_ = std::min(pub_filled_ + 1, published_.size());
  least_.push(t.holds() ? -t.c_m : -std::numeric_limits<double>::infinity());
  held_steps_ = t.holds() ? std::min(held_steps_ + 1, commit_steps_) : 0;
  last_ = t;
  return t;
}

}  // namespace skein
