// The leader's reference generators: the horizontal waypoint path and the vertical profile.
//
// Smooth move (1-D): covering distance D at cruise speed V with peak acceleration a uses
// cosine speed ramps of duration Ta = pi V / (2 a):
//   ramp up   s(t) = V/2 (t - Ta/pi sin(pi t / Ta)),  speed V/2 (1 - cos(pi t / Ta))
//   cruise    speed V
//   ramp down the mirror image. If D < V Ta the cruise speed is lowered to D / Ta.
//
// Path: waypoints joined by straight lines, every interior corner rounded by a circular arc
// of radius R tangent to both legs (tangent length R tan(alpha/2), alpha the turn angle).
// The reference point moves along the path by one smooth move starting at start_s; its
// tangent is defined everywhere (first/last leg direction before and after), so the
// formation frame never flips. Altitude: a sequence of climbs (smooth moves in z at the
// given rate) and holds, starting at start_s.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace skein {

struct SmoothMove {
  double distance = 0.0;
  double speed = 0.0;      // cruise (possibly lowered)
  double ramp_s = 0.0;     // Ta
  double duration_s = 0.0;
  static SmoothMove plan(double distance, double cruise_speed, double accel);
  struct Sample {
    double s = 0.0, speed = 0.0, accel = 0.0;
  };
  Sample at(double t_s) const;  // t from the start of the move, clamped to [0, duration]
};

struct PathSample {
  Eigen::Vector2d p_W = Eigen::Vector2d::Zero();
  Eigen::Vector2d v_W = Eigen::Vector2d::Zero();
  Eigen::Vector2d tangent_W = Eigen::Vector2d::UnitX();
  bool in_turn = false;   // on a corner arc
  bool cruising = false;  // at cruise speed (not ramping, not stopped)
  bool moving = false;
};

struct PathParams {
  std::vector<Eigen::Vector2d> waypoints_m;
  std::vector<double> turn_radius_m;  // per waypoint (ignored at the ends); NaN -> default
  double default_turn_radius_m = 4.0;
  double cruise_speed_mps = 2.0;
  double accel_mps2 = 0.5;
  double start_s = 0.0;
  double initial_heading_rad = 0.0;  // tangent of a path with a single waypoint
};

class PathReference {
 public:
  explicit PathReference(const PathParams& params);  // throws std::invalid_argument
  PathSample at(double t_s) const;
  double length_m() const { return length_; }
  double end_time_s() const { return start_s_ + move_.duration_s; }
  /// The point of the path nearest to each waypoint (corners: arc midpoints).
  const std::vector<Eigen::Vector2d>& pass_points() const { return pass_points_; }

 private:
  struct Piece {
    bool arc = false;
    Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();  // line a -> b
    Eigen::Vector2d center = Eigen::Vector2d::Zero();  // arc
    double radius = 0, start_angle = 0, sweep = 0;  // sweep > 0: counter-clockwise
    double s0 = 0, length = 0;
  };
  void sample_piece(const Piece& pc, double s_local, PathSample* out) const;
  std::vector<Piece> pieces_;
  std::vector<Eigen::Vector2d> pass_points_;
  SmoothMove move_;
  double start_s_ = 0.0, length_ = 0.0;
  Eigen::Vector2d start_, heading_;
};

struct AltitudeSegment {
  bool hold = false;
  double target_m = 0.0;   // climb/descent
  double rate_mps = 0.0;   // climb/descent, > 0
  double hold_s = 0.0;     // hold
};

struct AltitudeParams {
  double initial_m = 10.0;
  std::vector<AltitudeSegment> segments;
  double accel_mps2 = 0.5;
  double start_s = 0.0;
};

struct AltitudeSample {
  double z_m = 0.0, vz_mps = 0.0;
  bool holding = true;  // not climbing or descending
};

class AltitudeProfile {
 public:
  explicit AltitudeProfile(const AltitudeParams& params);
  AltitudeSample at(double t_s) const;
  double end_time_s() const { return end_s_; }

 private:
  struct Seg {
    double t0 = 0, z0 = 0, dir = 0;
    SmoothMove move;
  };
  std::vector<Seg> segs_;
  double initial_ = 0.0, end_s_ = 0.0;
};

}  // namespace skein
