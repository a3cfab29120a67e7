#include "skein/control/knots.hpp"

#include <cassert>

namespace skein {

int knot_count(int samples, int knot_steps) {
  if (knot_steps < 1 || samples < 1 || (samples - 1) % knot_steps != 0) return 0;
  return (samples - 1) / knot_steps + 1;
}

void fill_between_knots(int knot_steps, double dt_s, std::vector<Eigen::Vector3d>* p, std::vector<Eigen::Vector3d>* v) {
  const std::size_t K = static_cast<std::size_t>(knot_steps);
  assert(knot_count(static_cast<int>(p->size()), knot_steps) > 0 && p->size() == v->size());
  const double h = static_cast<double>(K) * dt_s;
  // Each interval reads its two knots only and writes between them: in place.
  for (std::size_t a = 0; a + K < p->size(); a += K) {
    const Eigen::Vector3d p0 = (*p)[a], v0 = (*v)[a], p1 = (*p)[a + K], v1 = (*v)[a + K];
    for (std::size_t r = 1; r < K; ++r) {
      const double s = static_cast<double>(r) / static_cast<double>(K), s2 = s * s, s3 = s2 * s;
      (*p)[a + r] = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * v0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * h * v1;
      (*v)[a + r] =
          ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * h * v0 + (-6 * s2 + 6 * s) * p1 + (3 * s2 - 2 * s) * h * v1) / h;
    }
  }
}

void fill_tangents_between_knots(int knot_steps, std::vector<Eigen::Vector2d>* t) {
  const std::size_t K = static_cast<std::size_t>(knot_steps);
  assert(knot_count(static_cast<int>(t->size()), knot_steps) > 0);
  for (std::size_t a = 0; a + K < t->size(); a += K) {
    const Eigen::Vector2d t0 = (*t)[a], t1 = (*t)[a + K];
    for (std::size_t r = 1; r < K; ++r) {
      const double s = static_cast<double>(r) / static_cast<double>(K);
      const Eigen::Vector2d between = (1 - s) * t0 + s * t1;
      // Opposite knots (a reversal within one interval) have no direction between them: the
      // earlier one holds until the next knot.
      (*t)[a + r] = between.norm() > 1e-9 ? Eigen::Vector2d(between.normalized()) : t0;
    }
  }
}

void through_knots(int knot_steps, FormationRefMsg* m) {
  if (knot_steps > 1) fill_between_knots(knot_steps, m->dt_s, &m->p_W, &m->v_W);
}

void through_knots(int knot_steps, LeaderTrajectoryMsg* m) {
  if (knot_steps <= 1) return;
  fill_between_knots(knot_steps, m->dt_s, &m->p_W, &m->v_W);
  fill_tangents_between_knots(knot_steps, &m->tangent_W);
}

}  // namespace skein
