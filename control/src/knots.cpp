#include "skein/control/knots.hpp"

#include <cassert>

namespace skein {

int knot_count(int samples, int knot_steps) {
  if (knot_steps < 1 || samples < 1 || (samples - 1) % knot_steps != 0) return 0;
  return (samples - 1) / knot_steps + 1;
}

namespace {
template <class V>
void keep_every(int k, std::vector<V>* x) {
  const int n = knot_count(static_cast<int>(x->size()), k);
  assert(n > 0);
  for (int m = 0; m < n; ++m) (*x)[static_cast<size_t>(m)] = (*x)[static_cast<size_t>(m * k)];
  x->resize(static_cast<size_t>(n));
}
}  // namespace

void keep_knots(int knot_steps, std::vector<Eigen::Vector3d>* p, std::vector<Eigen::Vector3d>* v) {
  keep_every(knot_steps, p);
  keep_every(knot_steps, v);
}

void expand_knots(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& v, int knot_steps,
                  double dt_s, std::vector<Eigen::Vector3d>* p_out, std::vector<Eigen::Vector3d>* v_out) {
  const int K = knot_steps;
  const std::size_t n = p.size();
  const std::size_t dense = n == 0 ? 0 : (n - 1) * static_cast<std::size_t>(K) + 1;
  p_out->resize(dense);
  v_out->resize(dense);
  if (n == 0) return;
  const double h = K * dt_s;
  for (std::size_t m = 0; m + 1 < n; ++m) {
    // The knot itself exactly (h v / h need not round back to v): knots are fixed points.
    (*p_out)[m * static_cast<std::size_t>(K)] = p[m];
    (*v_out)[m * static_cast<std::size_t>(K)] = v[m];
    for (int r = 1; r < K; ++r) {
      const double s = static_cast<double>(r) / K, s2 = s * s, s3 = s2 * s;
      const std::size_t j = m * static_cast<std::size_t>(K) + static_cast<std::size_t>(r);
      (*p_out)[j] = (2 * s3 - 3 * s2 + 1) * p[m] + (s3 - 2 * s2 + s) * h * v[m] + (-2 * s3 + 3 * s2) * p[m + 1] +
                    (s3 - s2) * h * v[m + 1];
      (*v_out)[j] = ((6 * s2 - 6 * s) * p[m] + (3 * s2 - 4 * s + 1) * h * v[m] + (-6 * s2 + 6 * s) * p[m + 1] +
                     (3 * s2 - 2 * s) * h * v[m + 1]) / h;
    }
  }
  (*p_out)[dense - 1] = p[n - 1];
  (*v_out)[dense - 1] = v[n - 1];
}

void expand_tangents(const std::vector<Eigen::Vector2d>& knots, int knot_steps, std::vector<Eigen::Vector2d>* out) {
  const std::size_t n = knots.size();
  const std::size_t K = static_cast<std::size_t>(knot_steps);
  out->resize(n == 0 ? 0 : (n - 1) * K + 1);
  if (n == 0) return;
  for (std::size_t m = 0; m + 1 < n; ++m) {
    (*out)[m * K] = knots[m];  // exactly, as for positions: knots are fixed points
    for (std::size_t r = 1; r < K; ++r) {
      const double s = static_cast<double>(r) / static_cast<double>(K);
      const Eigen::Vector2d t = (1 - s) * knots[m] + s * knots[m + 1];
      // Opposite knots (a reversal within one interval) have no direction between them: the
      // earlier one holds until the next knot.
      (*out)[m * K + r] = t.norm() > 1e-9 ? Eigen::Vector2d(t.normalized()) : knots[m];
    }
  }
  out->back() = knots.back();
}

void through_knots(int knot_steps, FormationRefMsg* m) {
  if (knot_steps <= 1) return;
  std::vector<Eigen::Vector3d> p = m->p_W, v = m->v_W;
  keep_knots(knot_steps, &p, &v);
  expand_knots(p, v, knot_steps, m->dt_s, &m->p_W, &m->v_W);
}

void through_knots(int knot_steps, LeaderTrajectoryMsg* m) {
  if (knot_steps <= 1) return;
  std::vector<Eigen::Vector3d> p = m->p_W, v = m->v_W;
  keep_knots(knot_steps, &p, &v);
  expand_knots(p, v, knot_steps, m->dt_s, &m->p_W, &m->v_W);
  std::vector<Eigen::Vector2d> t = m->tangent_W;
  keep_every(knot_steps, &t);
  expand_tangents(t, knot_steps, &m->tangent_W);
}

}  // namespace skein
