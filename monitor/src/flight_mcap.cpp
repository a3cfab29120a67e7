#include "skein/monitor/flight_mcap.hpp"

#include <algorithm>
#include <cmath>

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

using nlohmann::json;

double mm(double v) { return std::round(v * 1000.0) / 1000.0; }  // the scene's resolution

json vec(const Eigen::Vector3d& p) { return {{"x", mm(p.x())}, {"y", mm(p.y())}, {"z", mm(p.z())}}; }

json color(double r, double g, double b, double a) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }

json pose(const Eigen::Vector3d& p) {
  return {{"position", vec(p)}, {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}};
}

json shape(const Eigen::Vector3d& p, double size, const json& c) {
  return {{"pose", pose(p)}, {"size", vec(Eigen::Vector3d::Constant(size))}, {"color", c}};
}

json line(int type, const json& points, double thickness, const json& c) {
  return {{"type", type},         {"pose", pose(Eigen::Vector3d::Zero())}, {"thickness", thickness},
          {"scale_invisible", false}, {"points", points}, {"color", c}, {"colors", json::array()},
          {"indices", json::array()}};
}

json time_of(std::uint64_t ns) { return {{"sec", ns / 1000000000ULL}, {"nsec", ns % 1000000000ULL}}; }

json entity(const std::string& id, std::uint64_t ns) {
  return {{"timestamp", time_of(ns)}, {"frame_id", "world"}, {"id", id},       {"lifetime", time_of(0)},
          {"frame_locked", false},    {"metadata", json::array()}, {"arrows", json::array()}, {"cubes", json::array()},
          {"spheres", json::array()}, {"cylinders", json::array()}, {"lines", json::array()}, {"triangles", json::array()},
          {"texts", json::array()},   {"models", json::array()}};
}

}  // namespace

FlightMcap::FlightMcap(mcap::Writer* out, const skein::Scenario& sc, std::string_view idl, std::int64_t origin_ns,
                       RecordingOptions options)
    : out_(out), sc_(sc), origin_ns_(origin_ns) {
  const auto every = [&](double hz) { return std::max<std::int64_t>(1, std::llround(1.0 / (hz * sc.control_dt_s))); };
  scene_every_ = every(options.scene_hz);
  // Trail points are taken on scene rows: a multiple of the scene's period.
  trail_every_ = std::max<std::int64_t>(1, every(options.trail_hz) / scene_every_) * scene_every_;
  reference_every_ = every(options.reference_hz);
  trail_points_ = static_cast<std::size_t>(std::llround(options.trail_s / (static_cast<double>(trail_every_) * sc.control_dt_s))) + 1;
  const std::string text(idl);
  state_schema_ = out_->add_schema("skein::msg::VehicleState", "omgidl", text);
  reference_schema_ = out_->add_schema("skein::msg::FormationReference", "omgidl", text);
  trajectory_schema_ = out_->add_schema("skein::msg::LeaderTrajectory", "omgidl", text);
  scene_schema_ = out_->add_schema("foxglove.SceneUpdate", "jsonschema", kSceneSchema);
  scene_channel_ = out_->add_channel(scene_schema_, "/skein/scene", "json");
}

std::uint64_t FlightMcap::log_ns(std::int64_t step) const {
  return static_cast<std::uint64_t>(origin_ns_ + std::llround(static_cast<double>(step) * sc_.control_dt_s * 1e9));
}

std::uint16_t FlightMcap::channel(std::map<int, std::uint16_t>* channels, std::uint16_t schema,
                                  const std::string& topic, int id) {
  const auto it = channels->find(id);
  if (it != channels->end()) return it->second;
  return (*channels)[id] = out_->add_channel(schema, topic, "cdr", {{"vehicle_id", std::to_string(id)}});
}

void FlightMcap::write(std::uint16_t ch, std::int64_t step, std::int64_t publish_ns, std::string_view data) {
  const std::uint64_t t = log_ns(step);
  out_->write(ch, t, publish_ns == kNoPublishTime ? t : static_cast<std::uint64_t>(publish_ns), data);
}

void FlightMcap::state(int id, std::int64_t step, std::int64_t publish_ns, std::string_view cdr) {
  write(channel(&state_channels_, state_schema_, "/skein/vehicle_" + std::to_string(id) + "/state", id), step,
        publish_ns, cdr);
}

void FlightMcap::reference(int id, std::int64_t step, std::int64_t publish_ns, std::string_view cdr) {
  if (step % reference_every_ != 0) return;
  write(channel(&reference_channels_, reference_schema_, "/skein/vehicle_" + std::to_string(id) + "/reference", id),
        step, publish_ns, cdr);
}

void FlightMcap::trajectory(int id, std::int64_t step, std::int64_t publish_ns, std::string_view cdr) {
  if (step % reference_every_ != 0) return;
  write(channel(&trajectory_channels_, trajectory_schema_, "/skein/leader_" + std::to_string(id) + "/trajectory", id),
        step, publish_ns, cdr);
}

json FlightMcap::scene(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states, const RowSummary& rs,
                       const std::map<int, FollowerCells>& judged) {
  const std::uint64_t t = log_ns(k);
  json entities = json::array();
  std::map<int, const skein::VehicleStateMsg*> by_id;
  for (const auto& s : states) by_id[s.vehicle_id] = &s;
  json avoiding = json::array();
  const double r_safe = sc_.avoidance.safe_radius_m;
  for (const auto& [id, s] : by_id) {
    auto& trail = trails_[id];
    if (k % trail_every_ == 0) trail.push_back(s->truth_p_W);
    while (trail.size() > trail_points_) trail.pop_front();
    json e = entity("vehicle_" + std::to_string(id), t);
    const bool leader = s->role == skein::Role::Leader;
    const json body = s->mode != skein::Mode::Tracking ? color(0.62, 0.62, 0.62, 1.0)
                      : leader                           ? color(0.95, 0.5, 0.05, 1.0)
                                                         : color(0.12, 0.47, 0.71, 1.0);
    e["spheres"].push_back(shape(s->truth_p_W, 0.35, body));
    const bool avoids = s->avoiding_id >= 0;
    e["spheres"].push_back(shape(s->truth_p_W, 2.0 * r_safe, avoids ? color(0.9, 0.1, 0.1, 0.3) : color(0.5, 0.5, 0.5, 0.12)));
    if (k % trail_every_ == 0) {  // its own entity, replaced at the trail's rate only
      json points = json::array();
      for (const auto& p : trail) points.push_back(vec(p));
      json tr = entity("trail_" + std::to_string(id), t);
      tr["lines"].push_back(line(0, points, 0.04, color(body["r"], body["g"], body["b"], 0.6)));
      entities.push_back(std::move(tr));
    }
    json label = {{"pose", pose(s->truth_p_W + Eigen::Vector3d(0, 0, 0.6))}, {"billboard", true}, {"font_size", 14.0},
                  {"scale_invisible", true}, {"color", color(1, 1, 1, 1)},
                  {"text", std::to_string(id) + (leader ? " leader" : "") + (s->mode != skein::Mode::Tracking ? std::string(" ") + to_string(s->mode) : "")}};
    e["texts"].push_back(label);
    e["metadata"] = json::array({json{{"key", "role"}, {"value", to_string(s->role)}},
                                 json{{"key", "mode"}, {"value", to_string(s->mode)}},
                                 json{{"key", "term"}, {"value", std::to_string(s->term)}}});
    if (const auto j = judged.find(id); j != judged.end()) {
      e["cubes"].push_back(shape(j->second.desired_W_m, 0.2, color(0.2, 0.75, 0.3, 0.9)));
      e["lines"].push_back(line(2, json::array({vec(s->truth_p_W), vec(j->second.desired_W_m)}), 0.02, color(0.2, 0.75, 0.3, 0.7)));
    }
    entities.push_back(std::move(e));
    if (avoids)
      if (const auto o = by_id.find(s->avoiding_id); o != by_id.end()) {
        avoiding.push_back(vec(s->truth_p_W));
        avoiding.push_back(vec(o->second->truth_p_W));
      }
  }
  json pairs = entity("pairs", t);
  if (!avoiding.empty()) pairs["lines"].push_back(line(2, avoiding, 0.06, color(0.9, 0.1, 0.1, 0.9)));
  const auto a = by_id.find(rs.pair[0]), b = by_id.find(rs.pair[1]);
  if (a != by_id.end() && b != by_id.end()) {
    // The closest pair: yellow, red once inside twice the safe radius.
    const bool close = rs.min_separation_m < 2.0 * r_safe;
    pairs["lines"].push_back(line(2, json::array({vec(a->second->truth_p_W), vec(b->second->truth_p_W)}), 0.03,
                                  close ? color(0.9, 0.1, 0.1, 0.8) : color(0.95, 0.85, 0.1, 0.6)));
  }
  entities.push_back(std::move(pairs));
  return {{"deletions", json::array()}, {"entities", std::move(entities)}};
}

void FlightMcap::row(std::int64_t k, const std::vector<skein::VehicleStateMsg>& states, const RowSummary& rs,
                     const std::map<int, FollowerCells>& judged) {
  if (k % scene_every_ != 0 && k != sc_.steps()) return;
  const std::string text = scene(k, states, rs, judged).dump();
  const std::uint64_t t = log_ns(k);
  out_->write(scene_channel_, t, t, text);
}

void FlightMcap::finish(const std::string& scenario_file_text, const nlohmann::json& summary) {
  char hash[24];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(sc_.hash));
  out_->add_metadata("scenario", {{"name", sc_.name}, {"hash", hash}, {"file", scenario_file_text}});
  out_->add_metadata("summary", {{"json", summary.dump(2)}});
}

}  // namespace skein::monitor
