#include "skein/control/motion_promise.hpp"

#include <algorithm>

namespace skein {

MotionPromise::MotionPromise(const MotionPromiseParams& p)
    : p_(p), commit_steps_(steps_in(p.commit_s, p.dt_s)), deviations_(steps_in(p.window_s, p.dt_s)), made_(commit_steps_) {}

bool MotionPromise::check(const Eigen::Vector3d& v_W) {
  // The ring holds the last commit_s of steps, one each: none of them has expired.
  const std::size_t n = made_.size();
  for (std::size_t i = 1; i <= filled_; ++i) {
    const Made& m = made_[(head_ + n - i) % n];
    if (!m.promise.holds()) continue;
    const double tau = static_cast<double>(i) * p_.dt_s;
    if ((v_W - m.v_W).norm() > m.promise.doubt_mps(tau) + 1e-9) {
      // Broken until the newest promise it made has expired.
      broken_until_ = std::max(broken_until_, last_promised_ + static_cast<std::int64_t>(commit_steps_) + 1);
      break;
    }
  }
  return broken();
}

Promise MotionPromise::step(const Eigen::Vector3d& v_W, double deviation_mps, double ref_accel_mps2, bool flying_plan) {
  deviations_.push(deviation_mps);
  Promise pr;
  if (flying_plan && !broken()) {
    pr.dv_mps = 2.0 * (deviations_.max() + p_.rate_margin_mps);
    pr.dv_rate_mps2 = ref_accel_mps2 + p_.accel_margin_mps2;
    last_promised_ = step_;
  }
  made_[head_] = Made{v_W, pr};
  head_ = (head_ + 1) % made_.size();
  filled_ = std::min(filled_ + 1, made_.size());
  ++step_;
  last_ = pr;
  return pr;
}

}  // namespace skein
