#include "skein/monitor/flight_mcap.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace skein::monitor {

namespace {

// The subset of Foxglove's foxglove.SceneUpdate that skein writes, as a JSON Schema
// (field names and meanings from Foxglove's published message schemas). Viewers know the
// type by its name; the schema says what a file's messages hold.
constexpr const char* kSceneSchema = R"json({
  "title": "foxglove.SceneUpdate",
  "description": "An update to the entities displayed in a 3D scene",
  "type": "object",
  "$defs": {
    "time": {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}},
    "vector3": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}},
    "quaternion": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}},
    "pose": {"type": "object", "properties": {"position": {"$ref": "#/$defs/vector3"}, "orientation": {"$ref": "#/$defs/quaternion"}}},
    "color": {"type": "object", "properties": {"r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}},
    "shape": {"type": "object", "properties": {"pose": {"$ref": "#/$defs/pose"}, "size": {"$ref": "#/$defs/vector3"}, "color": {"$ref": "#/$defs/color"}}},
    "line": {"type": "object", "properties": {
      "type": {"description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST", "type": "integer"},
      "pose": {"$ref": "#/$defs/pose"}, "thickness": {"type": "number"}, "scale_invisible": {"type": "boolean"},
      "points": {"type": "array", "items": {"$ref": "#/$defs/vector3"}}, "color": {"$ref": "#/$defs/color"},
      "colors": {"type": "array", "items": {"$ref": "#/$defs/color"}}, "indices": {"type": "array", "items": {"type": "integer"}}}},
    "text": {"type": "object", "properties": {"pose": {"$ref": "#/$defs/pose"}, "billboard": {"type": "boolean"}, "font_size": {"type": "number"},
      "scale_invisible": {"type": "boolean"}, "color": {"$ref": "#/$defs/color"}, "text": {"type": "string"}}}
  },
  "properties": {
    "deletions": {"type": "array", "items": {"type": "object", "properties": {"timestamp": {"$ref": "#/$defs/time"}, "type": {"type": "integer"}, "id": {"type": "string"}}}},
    "entities": {"type": "array", "items": {"title": "foxglove.SceneEntity", "type": "object", "properties": {
      "timestamp": {"$ref": "#/$defs/time"}, "frame_id": {"type": "string"}, "id": {"type": "string"},
      "lifetime": {"$ref": "#/$defs/time"}, "frame_locked": {"type": "boolean"},
      "metadata": {"type": "array", "items": {"type": "object", "properties": {"key": {"type": "string"}, "value": {"type": "string"}}}},
      "arrows": {"type": "array"}, "cubes": {"type": "array", "items": {"$ref": "#/$defs/shape"}},
      "spheres": {"type": "array", "items": {"$ref": "#/$defs/shape"}}, "cylinders": {"type": "array"},
      "lines": {"type": "array", "items": {"$ref": "#/$defs/line"}}, "triangles": {"type": "array"},
      "texts": {"type": "array", "items": {"$ref": "#/$defs/text"}}, "models": {"type": "array"}}}}
  }
})json";

struct Color {
  double r, g, b, a;
};
/// The scene's JSON, written straight into one string (building it as a JSON value cost
/// 190 us a scene for four vehicles; this, a tenth of that).
class Scene {
 public:
  explicit Scene(std::string* out) : o_(*out) { o_.clear(); }
  void raw(std::string_view s) { o_ += s; }
  void num(double v) {  // to the millimetre (what a viewer can show of a swarm)
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, std::round(v * 1000.0) / 1000.0, std::chars_format::general, 10);
    o_.append(buf, static_cast<std::size_t>(r.ptr - buf));
  }
  void str(std::string_view s) {  // ids, roles, modes: no character needs escaping
    o_ += '"';
    o_ += s;
    o_ += '"';
  }
  void vec(const Eigen::Vector3d& p) {
    raw("{\"x\":");
    num(p.x());
    raw(",\"y\":");
    num(p.y());
    raw(",\"z\":");
    num(p.z());
    raw("}");
  }
  void color(const Color& c) {
    raw("{\"r\":");
    num(c.r);
    raw(",\"g\":");
    num(c.g);
    raw(",\"b\":");
    num(c.b);
    raw(",\"a\":");
    num(c.a);
    raw("}");
  }
  void pose(const Eigen::Vector3d& p) {
    raw("{\"position\":");
    vec(p);
    raw(",\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}}");
  }
  void shape(const Eigen::Vector3d& p, double size, const Color& c) {
    raw("{\"pose\":");
    pose(p);
    raw(",\"size\":");
    vec(Eigen::Vector3d::Constant(size));
    raw(",\"color\":");
    color(c);
    raw("}");
  }
  /// A line primitive of type (0 strip, 2 list) through points.
  template <class Points>
  void line(int type, const Points& points, double thickness, const Color& c) {
    raw("{\"type\":");
    num(type);
    raw(",\"pose\":");
    pose(Eigen::Vector3d::Zero());
    raw(",\"thickness\":");
    num(thickness);
    raw(",\"scale_invisible\":false,\"points\":[");
    bool first = true;
    for (const Eigen::Vector3d& p : points) {
      if (!first) raw(",");
      first = false;
      vec(p);
    }
    raw("],\"color\":");
    color(c);
    raw(",\"colors\":[],\"indices\":[]}");
  }
  /// Opens an entity; then the primitive arrays in order, each by open_array/close_array.
  void open_entity(std::string_view id, std::uint64_t ns) {
    raw("{\"timestamp\":");
    time(ns);
    raw(",\"frame_id\":\"world\",\"id\":");
    str(id);
    raw(",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":false");
  }
  void close_entity() { raw("}"); }
  void time(std::uint64_t ns) {
    raw("{\"sec\":");
    o_ += std::to_string(ns / 1000000000ULL);
    raw(",\"nsec\":");
    o_ += std::to_string(ns % 1000000000ULL);
    raw("}");
  }

 private:
  std::string& o_;
};

}  // namespace

RecordingOptions RecordingOptions::for_swarm(std::size_t vehicles) {
  RecordingOptions o;
  if (vehicles <= kLargeSwarm) return o;
  o.scene_hz = 1.0;
  o.trail_s = 0.0;
  o.trail_hz = 1.0;
  o.reference_hz = 0.2;
  return o;
}

FlightMcap::FlightMcap(mcap::Writer* out, const skein::Scenario& sc, std::string_view idl, std::int64_t origin_ns,
                       std::optional<RecordingOptions> given)
    : out_(out), sc_(sc), origin_ns_(origin_ns) {
  const RecordingOptions options = given.value_or(RecordingOptions::for_swarm(sc.vehicles.size()));
  const auto every = [&](double hz) { return std::max<std::int64_t>(1, std::llround(1.0 / (hz * sc.control_dt_s))); };
  scene_every_ = every(options.scene_hz);
  // Trail points are taken on scene rows: a multiple of the scene's period.
  trail_every_ = std::max<std::int64_t>(1, every(options.trail_hz) / scene_every_) * scene_every_;
  reference_every_ = every(options.reference_hz);
  trail_points_ = static_cast<std::size_t>(std::llround(options.trail_s / (static_cast<double>(trail_every_) * sc.control_dt_s))) + 1;
  const std::string text(idl);
  state_schema_ = out_->add_schema(sc.compact_states ? "skein::msg::CompactVehicleState" : "skein::msg::VehicleState",
                                   "omgidl", text);
  reference_schema_ = out_->add_schema("skein::msg::FormationReference", "omgidl", text);
  trajectory_schema_ = out_->add_schema("skein::msg::LeaderTrajectory", "omgidl", text);
  scene_schema_ = out_->add_schema("foxglove.SceneUpdate", "jsonschema", kSceneSchema);
  scene_channel_ = out_->add_channel(scene_schema_, "/skein/scene", "json");
}

std::uint64_t FlightMcap::log_ns(std::int64_t step) const {
  return static_cast<std::uint64_t>(origin_ns_ + std::llround(static_cast<double>(step) * sc_.control_dt_s * 1e9));
}

std::uint16_t FlightMcap::channel(std::map<int, std::uint16_t>* channels, std::uint16_t schema, const char* kind,
                                  const char* what, int id) {
  const auto it = channels->find(id);
  if (it != channels->end()) return it->second;
  return (*channels)[id] = out_->add_channel(schema, std::string("/skein/") + kind + "_" + std::to_string(id) + "/" + what,
                                              "cdr", {{"vehicle_id", std::to_string(id)}});
}

void FlightMcap::write(std::uint16_t ch, std::int64_t step, std::int64_t publish_ns, std::string_view data) {
  const std::uint64_t t = log_ns(step);
  out_->write(ch, t, publish_ns == kNoPublishTime ? t : static_cast<std::uint64_t>(publish_ns), data);
}

void FlightMcap::state(int id, std::int64_t step, std::int64_t publish_ns, std::string_view cdr) {
  write(channel(&state_channels_, state_schema_, "vehicle", "state", id), step, publish_ns, cdr);
}

void FlightMcap::reference(int id, std::int64_t step, std::int64_t publish_ns, std::string_view cdr) {
  if (!records_reference(step)) return;
  write(channel(&reference_channels_, reference_schema_, "vehicle", "reference", id), step, publish_ns, cdr);
}

void FlightMcap::trajectory(int id, std::int64_t step, std::int64_t publish_ns, std::string_view cdr) {
  if (!records_reference(step)) return;
  write(channel(&trajectory_channels_, trajectory_schema_, "leader", "trajectory", id), step, publish_ns, cdr);
}

const std::string& FlightMcap::scene(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states,
                                    const RowSummary& rs, const std::map<int, FollowerCells>& judged) {
  const std::uint64_t t = log_ns(k);
  by_id_.clear();
  for (const auto& s : states) by_id_[s.vehicle_id] = &s;
  avoiding_.clear();
  const double r_safe = sc_.avoidance.safe_radius_m;
  const Color grey{0.62, 0.62, 0.62, 1.0}, orange{0.95, 0.5, 0.05, 1.0}, blue{0.12, 0.47, 0.71, 1.0};
  const Color green{0.2, 0.75, 0.3, 0.9}, red{0.9, 0.1, 0.1, 0.9};
  Scene o(&scene_);
  o.raw("{\"deletions\":[],\"entities\":[");
  bool first = true;
  auto next = [&] {
    if (!first) o.raw(",");
    first = false;
  };
  for (const auto& [id, s] : by_id_) {
    auto& trail = trails_[id];
    if (k % trail_every_ == 0) trail.push_back(s->truth_p_W);
    while (trail.size() > trail_points_) trail.pop_front();
    const bool leader = s->role == skein::Role::Leader;
    const bool tracking = s->mode == skein::Mode::Tracking;
    const Color body = !tracking ? grey : leader ? orange : blue;
    const bool avoids = s->avoiding_id >= 0;
    const std::string name = std::to_string(id);
    next();
    o.open_entity("vehicle_" + name, t);
    o.raw(",\"metadata\":[{\"key\":\"role\",\"value\":");
    o.str(to_string(s->role));
    o.raw("},{\"key\":\"mode\",\"value\":");
    o.str(to_string(s->mode));
    o.raw("},{\"key\":\"term\",\"value\":");
    o.str(std::to_string(s->term));
    o.raw("}],\"arrows\":[],\"cubes\":[");
    const auto j = judged.find(id);
    if (j != judged.end()) o.shape(j->second.desired_W_m, 0.2, green);
    o.raw("],\"spheres\":[");
    o.shape(s->truth_p_W, 0.35, body);
    o.raw(",");
    o.shape(s->truth_p_W, 2.0 * r_safe, avoids ? Color{0.9, 0.1, 0.1, 0.3} : Color{0.5, 0.5, 0.5, 0.12});
    o.raw("],\"cylinders\":[],\"lines\":[");
    if (j != judged.end())
      o.line(2, std::array<Eigen::Vector3d, 2>{s->truth_p_W, j->second.desired_W_m}, 0.02, Color{0.2, 0.75, 0.3, 0.7});
    o.raw("],\"triangles\":[],\"texts\":[{\"pose\":");
    o.pose(s->truth_p_W + Eigen::Vector3d(0, 0, 0.6));
    o.raw(",\"billboard\":true,\"font_size\":14,\"scale_invisible\":true,\"color\":");
    o.color(Color{1, 1, 1, 1});
    o.raw(",\"text\":");
    o.str(name + (leader ? " leader" : "") + (tracking ? "" : std::string(" ") + to_string(s->mode)));
    o.raw("}],\"models\":[]");
    o.close_entity();
    if (k % trail_every_ == 0) {  // its own entity, replaced at the trail's rate only
      next();
      o.open_entity("trail_" + name, t);
      o.raw(",\"metadata\":[],\"arrows\":[],\"cubes\":[],\"spheres\":[],\"cylinders\":[],\"lines\":[");
      o.line(0, trail, 0.04, Color{body.r, body.g, body.b, 0.6});
      o.raw("],\"triangles\":[],\"texts\":[],\"models\":[]");
      o.close_entity();
    }
    if (avoids)
      if (const auto other = by_id_.find(s->avoiding_id); other != by_id_.end()) {
        avoiding_.push_back(s->truth_p_W);
        avoiding_.push_back(other->second->truth_p_W);
      }
  }
  next();
  o.open_entity("pairs", t);
  o.raw(",\"metadata\":[],\"arrows\":[],\"cubes\":[],\"spheres\":[],\"cylinders\":[],\"lines\":[");
  bool any = false;
  if (!avoiding_.empty()) {
    o.line(2, avoiding_, 0.06, red);
    any = true;
  }
  const auto a = by_id_.find(rs.pair[0]), b = by_id_.find(rs.pair[1]);
  if (a != by_id_.end() && b != by_id_.end()) {
    // The closest pair: yellow, red once inside twice the safe radius.
    if (any) o.raw(",");
    const bool close = rs.min_separation_m < 2.0 * r_safe;
    o.line(2, std::array<Eigen::Vector3d, 2>{a->second->truth_p_W, b->second->truth_p_W}, 0.03,
           close ? Color{0.9, 0.1, 0.1, 0.8} : Color{0.95, 0.85, 0.1, 0.6});
  }
  o.raw("],\"triangles\":[],\"texts\":[],\"models\":[]");
  o.close_entity();
  o.raw("]}");
  return scene_;
}

void FlightMcap::row(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states, const RowSummary& rs,
                     const std::map<int, FollowerCells>& judged) {
  if (k % scene_every_ != 0 && k != sc_.steps()) return;
  const std::uint64_t t = log_ns(k);
  out_->write(scene_channel_, t, t, scene(k, states, rs, judged));
}

void FlightMcap::finish(const std::string& scenario_file_text, const nlohmann::json& summary) {
  char hash[24];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(sc_.hash));
  out_->add_metadata("scenario", {{"name", sc_.name}, {"hash", hash}, {"file", scenario_file_text}});
  out_->add_metadata("summary", {{"json", summary.dump(2)}});
}

}  // namespace skein::monitor
