// Classic fixed-step fourth-order Runge-Kutta for x_dot = f(x), x a fixed-size Eigen vector.
#pragma once

namespace skein::plant {

template <typename Vector, typename F>
Vector rk4_step(const F& f, const Vector& x, double dt_s) {
  const Vector k1 = f(x);
  const Vector k2 = f(x + 0.5 * dt_s * k1);
  const Vector k3 = f(x + 0.5 * dt_s * k2);
  const Vector k4 = f(x + dt_s * k3);
  return x + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace skein::plant
