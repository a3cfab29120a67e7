#include "skein/control/safety.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace skein {
namespace {

constexpr double kTol = 1e-9;

bool violates(const HalfSpace& h, const Eigen::Vector3d& w) { return h.n.dot(w) > h.b + kTol * (1.0 + std::abs(h.b)); }

/// On the line p + t d (|d| = 1) inside the ball, under hs[0..m), the point nearest target.
bool on_line(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const HalfSpace* hs, int m, double radius,
             const Eigen::Vector3d& target, Eigen::Vector3d* out) {
  const double pd = p.dot(d), disc = pd * pd + radius * radius - p.squaredNorm();
  if (disc < 0) return false;
  double lo = -pd - std::sqrt(disc), hi = -pd + std::sqrt(disc);
  for (int k = 0; k < m; ++k) {
    const double nd = hs[k].n.dot(d), rhs = hs[k].b - hs[k].n.dot(p);
    if (std::abs(nd) < 1e-12) {
      if (rhs < -kTol * (1.0 + std::abs(hs[k].b))) return false;  // parallel and violated everywhere
      continue;
    }
    if (nd > 0)
      hi = std::min(hi, rhs / nd);
    else
      lo = std::max(lo, rhs / nd);
    if (lo > hi + kTol) return false;
  }
  *out = p + std::clamp((target - p).dot(d), lo, std::max(lo, hi)) * d;
  return true;
}

/// On the plane n . w = b inside the ball, under hs[0..m), the point nearest target.
bool on_plane(const HalfSpace& pl, const HalfSpace* hs, int m, double radius, const Eigen::Vector3d& target,
              Eigen::Vector3d* out) {
  const double nn = pl.n.squaredNorm();
  const Eigen::Vector3d c = pl.n * (pl.b / nn);  // the plane's point nearest the origin
  const double r2 = radius * radius - c.squaredNorm();
  if (r2 < 0) return false;
  Eigen::Vector3d w = target - pl.n * ((pl.n.dot(target) - pl.b) / nn);
  const double off = (w - c).norm(), rd = std::sqrt(r2);
  if (off > rd) w = c + (w - c) * (rd / off);
  for (int j = 0; j < m; ++j) {
    if (!violates(hs[j], w)) continue;
    // The optimum lies on the line where the two planes meet.
    const Eigen::Vector3d& n1 = pl.n;
    const Eigen::Vector3d& n2 = hs[j].n;
    Eigen::Vector3d dir = n1.cross(n2);
    const double det = dir.squaredNorm();  // |n1|^2 |n2|^2 - (n1 . n2)^2
    if (det < 1e-18) return false;         // parallel: hs[j] is violated all over the plane
    const double n12 = n1.dot(n2);
    const Eigen::Vector3d p =
        ((pl.b * n2.squaredNorm() - hs[j].b * n12) * n1 + (hs[j].b * nn - pl.b * n12) * n2) / det;
    dir /= std::sqrt(det);
    if (!on_line(p, dir, hs, j, radius, target, &w)) return false;
  }
  *out = w;
  return true;
}

}  // namespace

void SafetyParams::validate() const {
  // Where the barrier's equations hold (a scenario's accepted ranges are narrower: the key
  // table, mission/keys.hpp).
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("safety.") + what);
  };
  require(std::isfinite(radius_m) && radius_m > 0, "radius_m: must be > 0");
  require(std::isfinite(buffer_m) && buffer_m >= 0, "buffer_m: must be >= 0");
  require(brake_fraction > 0 && brake_fraction < 1, "brake_fraction: must be in (0, 1)");
  require(std::isfinite(gamma) && gamma > 0, "gamma: must be > 0");
  require(std::isfinite(max_age_s) && max_age_s > 0, "max_age_s: must be > 0");
  require(std::isfinite(layer_m) && layer_m > 0, "layer_m: must be > 0");
  require(std::isfinite(range_m) && range_m > radius_m + buffer_m, "range_m: must exceed radius_m + buffer_m");
  require(std::isfinite(intent_max_age_s) && intent_max_age_s > 0, "intent_max_age_s: must be > 0");
  require(std::isfinite(forget_after_s) && forget_after_s >= max_age_s, "forget_after_s: must be at least max_age_s");
  // A tube of zero would read as no plan at all (plan_tube.hpp).
  require(std::isfinite(tube_margin_m) && tube_margin_m > 0, "tube_margin_m: must be > 0");
  require(std::isfinite(tube_rate_margin_mps) && tube_rate_margin_mps >= 0, "tube_rate_margin_mps: must be >= 0");
}

bool project_into(const HalfSpace* hs, int m, double radius, const Eigen::Vector3d& target, Eigen::Vector3d* out) {
  Eigen::Vector3d w = target;
  if (const double n = w.norm(); n > radius) w *= radius / n;
  for (int i = 0; i < m; ++i)
    if (violates(hs[i], w) && !on_plane(hs[i], hs, i, radius, target, &w)) return false;
  *out = w;
  return true;
}

PairBarrier pair_barrier(const Eigen::Vector3d& dp, const Eigen::Vector3d& dv, double r_m, double sigma_mps,
                         double pair_brake_mps2, double share, const Eigen::Vector3d& offset_W,
                         const SafetyParams& p, double brake_mps2) {
  PairBarrier out;
  const double d = dp.norm();
  // Coincident: no line of sight; up is as good a way apart as any.
  const Eigen::Vector3d n = d > 1e-9 ? Eigen::Vector3d(dp / d) : Eigen::Vector3d::UnitZ();
  const double closing = n.dot(dv);  // d', > 0 opening
  const double vt2 = std::max(0.0, dv.squaredNorm() - closing * closing);
  const double delta = d - p.radius_m - p.buffer_m - r_m;
  out.a = -n;
  const double A = pair_brake_mps2;
  if (delta <= 1e-6) {
    out.inside = true;
    out.h = -std::sqrt(2.0 * A * std::max(0.0, -delta)) + closing - sigma_mps;
    out.b = -brake_mps2 + n.dot(offset_W);  // push apart at the braking bound
    return out;
  }
  const double s = std::sqrt(2.0 * A * delta);
  out.h = s + closing - sigma_mps;
  const double c = p.gamma * out.h * out.h * out.h + A * closing / s + vt2 / std::max(d, 1e-9);
  out.b = share * c + n.dot(offset_W);
  return out;
}

SafetyOutcome SafetyFilter::filter(const SafetySelf& self, const Eigen::Vector3d& u_nominal,
                                   const std::vector<SafetyNeighbour>& others, SafetyMemory* memory) const {
  SafetyOutcome out;
  const double alpha = b_.accel_mps2, brake = b_.brake_mps2(p_), T = b_.lag_s;
  const double D = p_.radius_m + p_.buffer_m;
  // Both vehicles flown on over the attitude loop's delay at what they fly now.
  const Eigen::Vector3d pi = self.p_W + self.v_W * T + 0.5 * T * T * self.a_W;
  const Eigen::Vector3d vi = self.v_W + self.a_W * T;

  struct Row {
    PairBarrier barrier;
    const SafetyNeighbour* who;
  };
  std::array<Row, kMaxConstraints> rows;
  int m = 0;
  const SafetyNeighbour* escape_from = nullptr;
  for (const SafetyNeighbour& o : others) {
    if (o.id == self.id) continue;
    if (o.id == memory->escape_from) escape_from = &o;
    if (self.holds_plan && o.holds_plan && o.plan_gap_m >= p_.radius_m - 1e-9) {  // budgets meet it exactly
      ++out.exempt;
      continue;
    }
    // Settled on a plan that crosses no other slot (it promises its motion), it leaves a
    // known neighbour off its own the whole constraint: so it keeps its plan and its
    // promise, which that neighbour may be judging it by. Not one squeezed: left every
    // constraint, it found no command that keeps them all. A slot that crosses others does
    // not give way: its vehicle flies into the one left the whole.
    if (self.settled && self.promising && !self.broken && o.cooperative && o.known && !o.holds_plan && !o.squeezed) {
      ++out.deferred;
      continue;
    }
    // Its sample flown on: at its acceleration while that is known (a fresh sample and the
    // lag), then at its velocity; what it may have done since is the ball.
    // Beyond max_age_s nothing is known of where it went: it is held at its reach then.
    const double stale_raw = std::max(0.0, o.age_s - b_.period_s);
    const double stale = std::min(stale_raw, p_.max_age_s);
    const double s = b_.period_s + stale + T, known = std::min(s, b_.period_s + T);
    const double r = 0.5 * alpha * stale * stale, sigma = alpha * stale;
    const Eigen::Vector3d pj = o.p_W + o.v_W * s + o.a_W * (known * (s - 0.5 * known));
    const Eigen::Vector3d vj = o.v_W + o.a_W * known;
    const Eigen::Vector3d dp = pi - pj;
    if (dp.norm() - r > p_.range_m) continue;
    ++out.considered;
    // Who takes what. A broken promise: the whole toward all (any may be relying on it). A
    // settled holder: half toward holders and the unknown. Any other (off its plan, or back
    // on it lately, where a settled one may still take it for off): the whole, but half
    // toward a neighbour it knows to be off its plan too.
    const bool halves = o.cooperative && !self.broken && (self.settled || (o.known && !o.holds_plan));
    const double pair_brake = halves ? 2.0 * brake : brake, share = halves ? 0.5 : 1.0;
    PairBarrier pb = pair_barrier(dp, vi - vj, r, sigma, pair_brake, share, self.offset_W, p_, brake);
    // Its promise bounds it too, from its sample to the end of the lag (motion_promise.hpp
    // (2)): the tighter of the two is judged. The reach holds while the sample is at most
    // max_age_s old, the promise while it is kept (its publisher covers a broken one alone).
    bool by_reach = true;
    if (!self.broken && o.promise.holds()) {
      const double tau = o.age_s + T;
      const PairBarrier pp = pair_barrier(pi - (o.p_W + o.v_W * tau), vi - o.v_W, o.promise.ball_m(tau),
                                          o.promise.doubt_mps(tau), pair_brake, share, self.offset_W, p_, brake);
      if (pp.h > pb.h || stale_raw > p_.max_age_s) {
        pb = pp;
        by_reach = false;
      }
    }
    out.stalest_s = std::max(out.stalest_s, stale_raw);
    out.beyond = out.beyond || (by_reach && stale_raw > p_.max_age_s);
    // Keep the kMaxConstraints smallest barriers, in ascending order.
    if (m == kMaxConstraints && pb.h >= rows[m - 1].barrier.h) continue;
    int at = m < kMaxConstraints ? m++ : m - 1;
    while (at > 0 && rows[at - 1].barrier.h > pb.h) {
      rows[at] = rows[at - 1];
      --at;
    }
    rows[at] = Row{pb, &o};
  }

  // The vertical escape: toward the layer while it lasts; over once the pair is apart
  // horizontally beyond the radius and not closing, or would be safe side by side (its
  // barrier at one altitude, its horizontal parts only, kClearBarrier_mps or more: a
  // formation's neighbour at its slot, or one far enough for its closing speed), or the
  // other is gone.
  if (memory->escape_from >= 0) {
    bool apart = escape_from == nullptr;
    if (!apart) {
      const Eigen::Vector2d dp = (self.p_W - escape_from->p_W).head<2>(), dv = (self.v_W - escape_from->v_W).head<2>();
      const Eigen::Vector3d dp3(dp.x(), dp.y(), 0.0), dv3(dv.x(), dv.y(), 0.0);
      const bool side_by_side_safe =
          pair_barrier(dp3, dv3, 0.0, 0.0, 2.0 * brake, 0.5, Eigen::Vector3d::Zero(), p_, brake).h >= kClearBarrier_mps;
      // The barrier counts the closing speed already: safe side by side is enough.
      apart = (dp.norm() > D + 0.25 && dp.dot(dv) >= 0.0) || side_by_side_safe;
    }
    if (apart || !p_.vertical_escape) memory->escape_from = -1;
    else memory->escape_z_m = escape_from->p_W.z() + std::copysign(p_.layer_m, memory->escape_z_m - escape_from->p_W.z());
  }

  std::array<HalfSpace, kMaxConstraints> hs;
  for (int i = 0; i < m; ++i) hs[static_cast<size_t>(i)] = HalfSpace{rows[static_cast<size_t>(i)].barrier.a, rows[static_cast<size_t>(i)].barrier.b};
  auto nominal = [&]() {
    Eigen::Vector3d u = u_nominal;
    if (memory->escape_from >= 0) {
      // Critically damped toward the layer at 1.5 rad/s.
      const double w = 1.5;
      u.z() = std::clamp(w * w * (memory->escape_z_m - self.p_W.z()) - 2.0 * w * self.v_W.z(), -alpha, alpha);
    }
    return u;
  };
  auto solve = [&](const Eigen::Vector3d& target, Eigen::Vector3d* u) {
    // A command that keeps every barrier passes as it is, even beyond the bound (the tilt
    // limit and the thrust range are the inner loop's): the filter only bounds its own.
    if (std::none_of(hs.begin(), hs.begin() + m, [&](const HalfSpace& h) { return violates(h, target); })) {
      *u = target;
      return true;
    }
    if (project_into(hs.data(), m, alpha, target, u)) return true;
    // Infeasible: relax every half-space by the least common slack that admits a command.
    // At the largest shortfall of u = 0 every half-space admits u = 0; bisect below it.
    double lo = 0.0, hi = 0.0;
    for (int i = 0; i < m; ++i) hi = std::max(hi, -hs[static_cast<size_t>(i)].b);
    std::array<HalfSpace, kMaxConstraints> relaxed = hs;
    auto relax = [&](double slack, Eigen::Vector3d* w) {
      for (int i = 0; i < m; ++i) relaxed[static_cast<size_t>(i)].b = hs[static_cast<size_t>(i)].b + slack;
      return project_into(relaxed.data(), m, alpha, target, w);
    };
    Eigen::Vector3d best = Eigen::Vector3d::Zero(), w;
    relax(hi, &best);
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (relax(mid, &w)) {
        hi = mid;
        best = w;
      } else {
        lo = mid;
      }
    }
    *u = best;
    return false;
  };

  Eigen::Vector3d u_hat = nominal();
  Eigen::Vector3d u;
  bool feasible = solve(u_hat, &u);
  auto binding_row = [&]() -> const Row* {
    for (int i = 0; i < m; ++i)  // ascending h: the first binding is the most urgent
      if (hs[static_cast<size_t>(i)].n.dot(u) >= hs[static_cast<size_t>(i)].b - 1e-6) return &rows[static_cast<size_t>(i)];
    return nullptr;
  };
  const Row* bind = binding_row();
  // A jam: the filter left less than kJamProgress of the way the nominal command asked for
  // (a symmetric crossing stalls at u = 0). A constraint that merely shapes the command (a
  // close neighbour in a turn) is no jam, and escaping from it would cost the formation its
  // altitude for as long as the two fly side by side.
  const double asked = u_hat.squaredNorm();
  const bool jammed = asked > kJamAsked_mps2 * kJamAsked_mps2 && u.dot(u_hat) < kJamProgress * asked;
  if (p_.vertical_escape && memory->escape_from < 0 && bind && jammed && bind->who->priority < self.priority &&
      std::abs(self.p_W.z() - bind->who->p_W.z()) < p_.layer_m) {
    // The lower priority of a binding pair gives way in the third dimension.
    memory->escape_from = bind->who->id;
    const double side = self.p_W.z() < bind->who->p_W.z() - 0.05 ? -1.0 : 1.0;
    memory->escape_z_m = bind->who->p_W.z() + side * p_.layer_m;
    u_hat = nominal();
    feasible = solve(u_hat, &u);
    bind = binding_row();
  }
  out.accel_mps2 = u;
  out.change_mps2 = u - u_nominal;
  out.escaping = memory->escape_from >= 0;
  out.binding = bind ? bind->who->id : -1;
  out.state = !feasible ? SafetyState::Fallback
                        : (out.change_mps2.squaredNorm() > 1e-18 ? SafetyState::Active : SafetyState::Idle);
  return out;
}

}  // namespace skein
