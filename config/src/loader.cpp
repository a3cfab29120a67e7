#include "skein/config/loader.hpp"
#include "skein/process/suggest.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "skein/mission/completion.hpp"
#include "skein/mission/keys.hpp"
#include "skein/process/process.hpp"

namespace skein::config {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Ctx {
  std::string file;
  std::map<std::string, YAML::Mark> marks;  // key path -> where it was written
  // Errors after which the file is still read (a value out of range, read on as the nearest
  // one inside; an unknown key), reported together with whatever comes next.
  mutable std::vector<std::string> errors;
  static constexpr std::size_t kMaxErrors = 20;

  std::string where(const YAML::Mark& m, const std::string& key, const std::string& msg) const {
    std::ostringstream o;
    o << file;
    if (m.line >= 0) o << ':' << m.line + 1 << ':' << m.column + 1;
    o << ": " << (key.empty() ? "" : key + ": ") << msg;
    return o.str();
  }
  /// An error the reading goes on after.
  void note(const YAML::Mark& m, const std::string& key, const std::string& msg) const {
    errors.push_back(where(m, key, msg));
    if (errors.size() >= kMaxErrors) raise();
  }
  [[noreturn]] void fail(const YAML::Mark& m, const std::string& key, const std::string& msg) const {
    errors.push_back(where(m, key, msg));
    raise();
  }
  /// A value of the wrong type or an unknown choice: noted, and the key is left at its
  /// default while the rest of the file is read (Map::opt, read_bound catch BadValue), so
  /// that every such error is reported at once.
  struct BadValue {};
  [[noreturn]] void bad_value(const YAML::Mark& m, const std::string& key, const std::string& msg) const {
    note(m, key, msg);
    throw BadValue{};
  }
  /// Every error so far, one per line (each printed after "error: "), in the file's order
  /// of reading.
  [[noreturn]] void raise() const {
    std::string all;
    for (std::size_t i = 0; i < errors.size(); ++i) all += (i ? "\nerror: " : "") + errors[i];
    if (errors.size() >= kMaxErrors) all += "\nerror: " + file + ": (stopped after " + std::to_string(kMaxErrors) + " errors)";
    throw ScenarioError(all);
  }

  /// The schema's entry for a key; a key the parser reads must have one (a programming
  /// error otherwise, caught by the tests that load every shipped scenario).
  const KeySpec& spec(const std::string& key) const {
    const KeySpec* s = find_key_spec(key);
    if (!s) throw std::logic_error("scenario key " + key + " has no entry in mission/src/keys.cpp");
    return *s;
  }
  /// v against the range of the schema key `spec_key`: v, or after noting that it is outside,
  /// the nearest value inside (the file is read on, to find its other errors).
  double check(const YAML::Mark& m, const std::string& key, const std::string& spec_key, double v) const {
    const KeySpec& s = spec(spec_key);
    if ((s.type == KeyType::Integer || s.type == KeyType::Integers) && v != std::floor(v))
      fail(m, key, "expected an integer");
    if (s.ranged() && !s.accepts(v)) {
      char b[40];
      std::snprintf(b, sizeof b, "%g", v);
      note(m, key, std::string("value ") + b + " outside " + s.range_text());
      const double lo = s.lo_open ? std::nextafter(s.lo, s.hi) : s.lo, hi = s.hi_open ? std::nextafter(s.hi, s.lo) : s.hi;
      return std::clamp(v, lo, hi);
    }
    return v;
  }
};

std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

template <typename T>
T scalar(const Ctx& ctx, const YAML::Node& n, const std::string& key);

/// A number must be written as one: a quoted "70" is a string.
void require_plain(const Ctx& ctx, const YAML::Node& n, const std::string& key, const char* what) {
  if (n.Tag() != "?" && n.Tag() != "tag:yaml.org,2002:int" && n.Tag() != "tag:yaml.org,2002:float" &&
      n.Tag() != "tag:yaml.org,2002:bool")
    ctx.bad_value(n.Mark(), key, std::string("expected ") + what + ", got the string \"" + n.Scalar() + "\"");
}

template <>
double scalar<double>(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) ctx.bad_value(n.Mark(), key, "expected a number");
  require_plain(ctx, n, key, "a number");
  double v;
  if (!YAML::convert<double>::decode(n, v)) ctx.bad_value(n.Mark(), key, "expected a number, got '" + n.Scalar() + "'");
  if (!std::isfinite(v)) ctx.bad_value(n.Mark(), key, "must be finite, got '" + n.Scalar() + "'");
  return v;
}
template <>
long long scalar<long long>(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) ctx.bad_value(n.Mark(), key, "expected an integer");
  require_plain(ctx, n, key, "an integer");
  long long v;
  if (!YAML::convert<long long>::decode(n, v)) ctx.bad_value(n.Mark(), key, "expected an integer, got '" + n.Scalar() + "'");
  return v;
}
template <>
int scalar<int>(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  const long long v = scalar<long long>(ctx, n, key);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    ctx.bad_value(n.Mark(), key, "expected an integer, got '" + n.Scalar() + "'");
  return static_cast<int>(v);
}
template <>
bool scalar<bool>(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  bool v;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) ctx.bad_value(n.Mark(), key, "expected true or false");
  require_plain(ctx, n, key, "true or false");
  return v;
}
template <>
std::string scalar<std::string>(const Ctx& ctx, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) ctx.bad_value(n.Mark(), key, "expected a string");
  return n.Scalar();
}

/// A mapping whose keys must all be consumed.
class Map {
 public:
  Map(Ctx& ctx, const YAML::Node& n, std::string path) : ctx_(ctx), n_(n), path_(std::move(path)) {
    if (!n.IsMap()) ctx.fail(n.Mark(), path_, "expected a mapping");
    std::set<std::string> seen;
    for (auto it = n.begin(); it != n.end(); ++it) {
      if (!it->first.IsScalar()) ctx.fail(it->first.Mark(), path_, "a key must be a plain name");
      const std::string k = it->first.Scalar();
      if (!seen.insert(k).second) ctx.fail(it->first.Mark(), join(path_, k), "duplicate key (written twice in this mapping)");
      ctx_.marks[join(path_, k)] = it->first.Mark();
    }
  }
  ~Map() noexcept(false) {
    if (std::uncaught_exceptions()) return;
    // What this mapping may hold: what it read, and every key the schema has under it.
    std::vector<std::string> known(used_.begin(), used_.end());
    const std::string here = schema_key(path_);
    for (const KeySpec& s : scenario_schema()) {
      if (!here.empty() && s.key.rfind(here + ".", 0) != 0) continue;
      const std::string rest = s.key.substr(here.empty() ? 0 : here.size() + 1);
      const std::string name = rest.substr(0, rest.find_first_of(".["));
      if (!name.empty() && name != "*") known.push_back(name);
    }
    for (auto it = n_.begin(); it != n_.end(); ++it) {
      const std::string k = it->first.Scalar();
      if (!used_.count(k)) ctx_.note(it->first.Mark(), join(path_, k), "unknown key" + process::suggestion(k, known));
    }
  }
  bool has(const std::string& k) const { return static_cast<bool>(n_[k]); }
  YAML::Node node(const std::string& k) {
    used_.insert(k);
    return n_[k];
  }
  YAML::Node need(const std::string& k) {
    if (!has(k)) {
      // A misspelling of it is the likeliest cause: named where it is written.
      for (auto it = n_.begin(); it != n_.end(); ++it) {
        const std::string w = it->first.Scalar();
        if (!used_.count(w) && process::suggestion(w, {k}) != "")
          ctx_.fail(it->first.Mark(), join(path_, w), "unknown key" + process::suggestion(w, {k}) +
                                                         "; " + k + " is required");
      }
      ctx_.fail(n_.Mark(), join(path_, k), "required key is missing");
    }
    return node(k);
  }
  template <typename T>
  void opt(const std::string& k, T* out) {
    if (!has(k)) return;
    try {
      *out = req<T>(k);
    } catch (const Ctx::BadValue&) {  // noted; the default stands
    }
  }
  /// The value at k, of its type and inside the schema's range for it.
  template <typename T>
  T req(const std::string& k) {
    const std::string key = join(path_, k);
    const YAML::Node n = need(k);
    if constexpr (std::is_same_v<T, int>) {  // the range is checked before narrowing
      const long long v = scalar<long long>(ctx_, n, key);
      return static_cast<int>(ctx_.check(n.Mark(), key, key, static_cast<double>(v)));
    } else if constexpr (std::is_same_v<T, double>) {
      return ctx_.check(n.Mark(), key, key, scalar<double>(ctx_, n, key));
    } else {
      (void)ctx_.spec(key);
      return scalar<T>(ctx_, n, key);
    }
  }
  void opt_deg(const std::string& k, double* out_rad) {
    if (has(k)) *out_rad = req<double>(k) * kDeg;
  }
  /// Reads every key of this mapping that the table binds to a member of *sc (keys/
  /// mission/keys.hpp), each into its member, in the table's order.
  void read_bound(skein::Scenario* sc);
  std::string key(const std::string& k) const { return join(path_, k); }
  Ctx& ctx() { return ctx_; }
  const YAML::Node& yaml() const { return n_; }

 private:
  Ctx& ctx_;
  YAML::Node n_;
  std::string path_;
  std::set<std::string> used_;
};

Eigen::Vector3d vec3(Map& m, const std::string& k);

void Map::read_bound(skein::Scenario* sc) {
  const std::string here = schema_key(path_);
  for (const KeySpec& s : scenario_schema()) {
    if (!s.field || s.parent() != here) continue;
    const std::string k = s.name();
    if (!has(k)) continue;
    struct Read {
      Map& m;
      const std::string& k;
      double scale;
      void operator()(std::monostate) const {}
      void operator()(double* v) const { *v = m.req<double>(k) * scale; }
      void operator()(int* v) const { *v = m.req<int>(k); }
      void operator()(bool* v) const { *v = m.req<bool>(k); }
      void operator()(std::uint64_t* v) const { *v = static_cast<std::uint64_t>(m.req<int>(k)); }
      void operator()(std::optional<double>* v) const { *v = m.req<double>(k) * scale; }
      void operator()(Eigen::Vector3d* v) const { *v = vec3(m, k) * scale; }
    };
    try {
      std::visit(Read{*this, k, s.scale}, s.field(*sc));
    } catch (const Ctx::BadValue&) {  // noted; the default stands
    }
  }
}

/// A list of numbers, each inside the range of the schema key `spec_key` (default: key's).
Eigen::VectorXd vec(const Ctx& ctx, const YAML::Node& n, const std::string& key, int min_size, int max_size,
                    const std::string& spec_key = "") {
  if (!n.IsSequence()) ctx.bad_value(n.Mark(), key, "expected a list of numbers");
  const int size = static_cast<int>(n.size());
  if (size < min_size || size > max_size)
    ctx.bad_value(n.Mark(), key, "expected " + (min_size == max_size ? std::to_string(min_size)
                                                               : std::to_string(min_size) + " to " + std::to_string(max_size)) +
                                " numbers, got " + std::to_string(size));
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) {
    const std::string ki = key + "[" + std::to_string(i) + "]";
    v(i) = ctx.check(n[i].Mark(), ki, spec_key.empty() ? key : spec_key, scalar<double>(ctx, n[i], ki));
  }
  return v;
}

Eigen::Vector3d vec3(Map& m, const std::string& k) { return vec(m.ctx(), m.node(k), m.key(k), 3, 3); }

/// Calls each(item) for every mapping of the list at parent's key (if present): one Map per
/// element, named key[i], so unknown keys and missing ones are reported where they are.
template <class Each>
void for_each_item(Map& parent, const std::string& key, Each each) {
  if (!parent.has(key)) return;
  const YAML::Node list = parent.node(key);
  if (!list.IsSequence()) parent.ctx().fail(list.Mark(), parent.key(key), "expected a list");
  for (size_t i = 0; i < list.size(); ++i) {
    Map item(parent.ctx(), list[i], parent.key(key) + "[" + std::to_string(i) + "]");
    each(item);
  }
}

void parse_vehicles(Map& root, skein::Scenario* sc) {
  Ctx& ctx = root.ctx();
  const YAML::Node list = root.need("vehicles");
  if (!list.IsSequence() || list.size() == 0) ctx.fail(list.Mark(), "vehicles", "expected a non-empty list");
  for (size_t i = 0; i < list.size(); ++i) {
    Map v(ctx, list[i], "vehicles[" + std::to_string(i) + "]");
    skein::VehicleSpec s;
    s.id = v.req<int>("id");
    const std::string role = v.req<std::string>("role");
    if (role == "leader") s.role = skein::Role::Leader;
    else if (role == "follower") s.role = skein::Role::Follower;
    else ctx.fail(list[i]["role"].Mark(), v.key("role"), "expected leader or follower, got '" + role + "'");
    sc->authored.position.push_back(v.has("position_m"));
    if (v.has("position_m")) s.initial_position_m = vec3(v, "position_m");
    else if (s.role == skein::Role::Leader) v.need("position_m");
    v.opt_deg("yaw_deg", &s.initial_yaw_rad);
    sc->vehicles.push_back(s);
  }
}

void parse_formation(Map& root, skein::Scenario* sc) {
  if (!root.has("formation")) return;
  Map f(root.ctx(), root.node("formation"), "formation");
  sc->initial_pattern = f.req<std::string>("initial");
  Map pats(root.ctx(), f.need("patterns"), "formation.patterns");
  for (auto it = pats.yaml().begin(); it != pats.yaml().end(); ++it) {
    skein::Pattern p;
    p.name = it->first.Scalar();
    Map offs(root.ctx(), pats.node(p.name), pats.key(p.name));
    for (auto jt = it->second.begin(); jt != it->second.end(); ++jt) {
      const std::string idk = jt->first.Scalar();
      const int id = scalar<int>(root.ctx(), jt->first, offs.key(idk));
      if (p.offsets_m.count(id)) root.ctx().fail(jt->first.Mark(), offs.key(idk), "follower " + idk + " has two slots");
      p.offsets_m[id] = vec(root.ctx(), offs.node(idk), offs.key(idk), 3, 3, "formation.patterns.*.*");
    }
    sc->patterns.push_back(p);
  }
  if (f.has("changes")) {
    const YAML::Node list = f.node("changes");
    if (!list.IsSequence()) root.ctx().fail(list.Mark(), "formation.changes", "expected a list");
    for (size_t i = 0; i < list.size(); ++i) {
      Map c(root.ctx(), list[i], "formation.changes[" + std::to_string(i) + "]");
      skein::PatternChange ch;
      ch.t_s = c.req<double>("t_s");
      ch.pattern = c.req<std::string>("pattern");
      c.opt("transition_s", &ch.transition_s);
      sc->pattern_changes.push_back(ch);
    }
  }
}

void parse_path(Map& root, skein::Scenario* sc) {
  Map p(root.ctx(), root.need("path"), "path");
  const YAML::Node wps = p.need("waypoints_m");
  if (!wps.IsSequence() || wps.size() == 0) root.ctx().fail(wps.Mark(), "path.waypoints_m", "expected a non-empty list");
  for (size_t i = 0; i < wps.size(); ++i) {
    const std::string key = "path.waypoints_m[" + std::to_string(i) + "]";
    Eigen::VectorXd w = vec(root.ctx(), wps[i], key, 2, 3, "path.waypoints_m");
    if (w.size() == 3) w(2) = root.ctx().check(wps[i][2].Mark(), key + "[2]", "path.turn_radius_m", w(2));
    sc->path.waypoints_m.emplace_back(w(0), w(1));
    sc->path.turn_radius_m.push_back(w.size() == 3 ? w(2) : std::numeric_limits<double>::quiet_NaN());
  }
  p.read_bound(sc);
  sc->authored.turn_radius = p.has("turn_radius_m");
  sc->authored.turn_radius_m = sc->path.turn_radius_m;
}

void parse_altitude(Map& root, skein::Scenario* sc) {
  if (!root.has("altitude")) return;
  Map a(root.ctx(), root.node("altitude"), "altitude");
  sc->authored.altitude_initial = a.has("initial_m");
  a.read_bound(sc);
  if (!a.has("segments")) return;
  const YAML::Node list = a.node("segments");
  if (!list.IsSequence()) root.ctx().fail(list.Mark(), "altitude.segments", "expected a list");
  for (size_t i = 0; i < list.size(); ++i) {
    Map s(root.ctx(), list[i], "altitude.segments[" + std::to_string(i) + "]");
    skein::AltitudeSegment seg;
    if (s.has("hold_s")) {
      seg.hold = true;
      seg.hold_s = s.req<double>("hold_s");
    } else {
      seg.target_m = s.req<double>("climb_to_m");
      seg.rate_mps = s.req<double>("rate_mps");
    }
    sc->altitude.segments.push_back(seg);
  }
}

void parse_events(Map& root, skein::Scenario* sc) {
  for_each_item(root, "events", [&](Map& e) {
    skein::ForceEvent f;
    f.t_s = e.req<double>("t_s");
    f.vehicle = e.req<int>("vehicle");
    e.opt("duration_s", &f.duration_s);
    f.force_W_N = vec3(e, "force_N");
    sc->force_events.push_back(f);
  });
}

void parse_controller(Map& root, skein::Scenario* sc) {
  if (!root.has("controller")) return;
  Map c(root.ctx(), root.node("controller"), "controller");
  skein::ControllerParams& p = sc->controller;
  c.read_bound(sc);
  if (c.has("formation_heading")) {
    const std::string h = c.req<std::string>("formation_heading");
    if (h != "path" && h != "velocity")
      c.ctx().note(c.yaml()["formation_heading"].Mark(), c.key("formation_heading"), "expected path or velocity, got '" + h + "'");
    p.heading_from_velocity = h == "velocity";
  }
  if (c.has("reference_mode")) {
    const std::string m = c.req<std::string>("reference_mode");
    if (m != "per_follower" && m != "trajectory")
      c.ctx().note(c.yaml()["reference_mode"].Mark(), c.key("reference_mode"), "expected per_follower or trajectory, got '" + m + "'");
    p.trajectory_references = m == "trajectory";
  }
  if (c.has("consensus")) {
    Map k(root.ctx(), c.node("consensus"), "controller.consensus");
    k.read_bound(sc);
    if (k.has("graph")) {
      const YAML::Node g = k.node("graph");
      if (g.IsScalar() && g.Scalar() == "all") {
        p.consensus.all_to_all = true;
      } else {
        Map gm(root.ctx(), g, "controller.consensus.graph");
        p.consensus.all_to_all = false;
        for (auto it = g.begin(); it != g.end(); ++it) {
          const std::string idk = it->first.Scalar();
          const int id = scalar<int>(root.ctx(), it->first, gm.key(idk));
          const YAML::Node nb = gm.node(idk);
          if (!nb.IsSequence()) root.ctx().fail(nb.Mark(), gm.key(idk), "expected a list of follower ids");
          for (size_t i = 0; i < nb.size(); ++i)
            p.consensus.neighbours[id].push_back(scalar<int>(root.ctx(), nb[i], gm.key(idk)));
        }
      }
    }
  }
}

void parse_plant(Map& root, skein::Scenario* sc) {
  if (!root.has("plant")) return;
  Map p(root.ctx(), root.node("plant"), "plant");
  p.read_bound(sc);
}

void parse_atmosphere(Map& root, skein::Scenario* sc) {
  if (root.has("disturbance"))
    root.ctx().fail(root.yaml()["disturbance"].Mark(), "disturbance",
                    "this section was split into `atmosphere` (wind, gusts, turbulence) and `sensors` "
                    "(scenarios/README.md)");
  if (!root.has("atmosphere")) return;
  Ctx& ctx = root.ctx();
  Map a(ctx, root.node("atmosphere"), "atmosphere");
  plant::AtmosphereParams& p = sc->atmosphere;
  a.read_bound(sc);
  if (a.has("profile")) {
    const std::string v = a.req<std::string>("profile");
    if (v == "uniform") p.profile = plant::WindProfile::Uniform;
    else if (v == "logarithmic") p.profile = plant::WindProfile::Logarithmic;
    else if (v == "power_law") p.profile = plant::WindProfile::PowerLaw;
    else ctx.note(a.yaml()["profile"].Mark(), a.key("profile"), "expected uniform, logarithmic or power_law, got '" + v + "'");
  }
  if (a.has("turbulence")) {
    plant::TurbulenceParams& t = p.turbulence;
    const YAML::Node n = a.node("turbulence");
    auto preset = [&](const YAML::Node& v, const std::string& key) {
      const std::string name = scalar<std::string>(ctx, v, key);
      if (name == "none") return;
      try {
        t.w20_mps = plant::TurbulenceParams::preset_w20_mps(name);
      } catch (const std::invalid_argument& e) {
        ctx.fail(v.Mark(), key, std::string(e.what()).substr(std::string(e.what()).find(':') + 2));
      }
      t.enabled = true;
    };
    if (n.IsScalar()) {
      preset(n, a.key("turbulence"));
    } else {
      Map m(ctx, n, a.key("turbulence"));
      if (m.has("preset") == m.has("wind_at_6m_mps"))
        ctx.fail(n.Mark(), m.key("preset"), "give exactly one of preset and wind_at_6m_mps");
      if (m.has("preset")) preset(m.node("preset"), m.key("preset"));
      if (m.has("wind_at_6m_mps")) {
        t.w20_mps = m.req<double>("wind_at_6m_mps");
        t.enabled = true;
      }
      sc->authored.turbulence_height = m.has("height_m");
      m.read_bound(sc);
    }
  }
  if (a.has("gusts")) {
    Map g(ctx, a.node("gusts"), a.key("gusts"));
    g.read_bound(sc);
    if (!g.has("sigma_vertical_mps")) p.gusts.sigma_vertical_mps = p.gusts.sigma_mps;  // isotropic unless told
  }
}

void parse_sensors(Map& root, skein::Scenario* sc) {
  if (root.has("sensors")) {
    Ctx& ctx = root.ctx();
    Map s(ctx, root.node("sensors"), "sensors");
    sc->sensors.enabled = true;
    for (const char* part : {"gnss", "attitude", "gyro"})
      if (s.has(part)) Map(ctx, s.node(part), s.key(part)).read_bound(sc);
  }
  if (root.has("estimator")) {
    Map(root.ctx(), root.node("estimator"), "estimator").read_bound(sc);
  }
}

std::vector<int> id_list(Map& m, const std::string& k) {
  std::vector<int> out;
  const YAML::Node n = m.node(k);
  if (!n.IsSequence()) m.ctx().fail(n.Mark(), m.key(k), "expected a list of vehicle ids");
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string ki = m.key(k) + "[" + std::to_string(i) + "]";
    out.push_back(static_cast<int>(m.ctx().check(n[i].Mark(), ki, ki, scalar<int>(m.ctx(), n[i], ki))));
  }
  return out;
}

void parse_impairment(Map& m, skein::Impairment* p) {
  double ms = 0;
  if (m.has("delay_ms")) {
    m.opt("delay_ms", &ms);
    p->delay_s = ms * 1e-3;
  }
  if (m.has("jitter_ms")) {
    m.opt("jitter_ms", &ms);
    p->jitter_s = ms * 1e-3;
  }
  if (m.has("jitter")) {
    const std::string j = m.req<std::string>("jitter");
    if (j != "uniform" && j != "normal")
      m.ctx().note(m.yaml()["jitter"].Mark(), m.key("jitter"), "expected uniform or normal, got '" + j + "'");
    p->jitter_normal = j == "normal";
  }
  m.opt("reorder", &p->reorder);
  if (m.has("loss") && m.yaml()["loss"].IsMap())
    m.ctx().note(m.node("loss").Mark(), m.key("loss"),
                 "expected a number (the fraction of samples lost); bursty loss is written "
                 "bursty: {loss: 0.3, mean_burst: 5}");
  else
    m.opt("loss", &p->loss);
  m.opt("duplicate", &p->duplicate);
  if (m.has("bursty")) {
    Map b(m.ctx(), m.node("bursty"), m.key("bursty"));
    p->bursty = true;
    if (b.has("mean_burst")) {
      // Loss rate and mean burst length: a bad state that loses everything.
      const double rate = b.req<double>("loss"), burst = b.req<double>("mean_burst");
      if (!(burst >= 1)) b.ctx().fail(b.yaml()["mean_burst"].Mark(), b.key("mean_burst"), "must be >= 1 sample");
      if (!(rate >= 0 && rate < 1)) b.ctx().fail(b.yaml()["loss"].Mark(), b.key("loss"), "must be in [0, 1)");
      p->p_bad_to_good = 1.0 / burst;
      p->p_good_to_bad = rate * p->p_bad_to_good / (1.0 - rate);
      p->loss_bad = 1.0;
      p->loss_good = 0.0;
    } else {
      b.opt("p_good_to_bad", &p->p_good_to_bad);
      b.opt("p_bad_to_good", &p->p_bad_to_good);
      b.opt("loss_good", &p->loss_good);
      b.opt("loss_bad", &p->loss_bad);
    }
  }
}

void parse_dds(Map& root, skein::Scenario* sc) {
  if (!root.has("dds")) return;
  Map d(root.ctx(), root.node("dds"), "dds");
  d.read_bound(sc);
  if (d.has("naming")) {
    const std::string n = d.req<std::string>("naming");
    if (n != "skein" && n != "ros2")
      d.ctx().note(d.yaml()["naming"].Mark(), d.key("naming"), "expected skein or ros2, got '" + n + "'");
    sc->ros2_naming = n == "ros2";
  }
}

void parse_network(Map& root, skein::Scenario* sc) {
  if (!root.has("network")) return;
  Ctx& ctx = root.ctx();
  Map n(ctx, root.node("network"), "network");
  skein::NetworkParams& p = sc->network;
  parse_impairment(n, &p.all);
  for_each_item(n, "links", [&](Map& l) {
    skein::LinkRule r;
    if (l.has("from")) r.from = id_list(l, "from");
    if (l.has("to")) r.to = id_list(l, "to");
    if (l.has("topics")) {
      const YAML::Node t = l.node("topics");
      if (!t.IsSequence()) ctx.fail(t.Mark(), l.key("topics"), "expected a list of states, references");
      for (size_t j = 0; j < t.size(); ++j) {
        const std::string c = scalar<std::string>(ctx, t[j], l.key("topics"));
        if (c == "states") r.classes.push_back(skein::TopicClass::States);
        else if (c == "references") r.classes.push_back(skein::TopicClass::References);
        else ctx.fail(t[j].Mark(), l.key("topics"), "expected states or references, got '" + c + "'");
      }
    }
    r.impairment = p.all;  // a rule starts from the defaults and overrides what it names
    parse_impairment(l, &r.impairment);
    p.links.push_back(r);
  });
  if (n.has("rate_kbps")) p.channel.rate_bps = n.req<double>("rate_kbps") * 1000.0;
  double queue_kb = 64;
  n.opt("queue_kb", &queue_kb);
  p.channel.queue_bytes = queue_kb * 1000.0;
  if (n.has("delivery")) {
    const std::string d = n.req<std::string>("delivery");
    if (d != "unicast" && d != "multicast")
      ctx.note(n.yaml()["delivery"].Mark(), n.key("delivery"), "expected unicast or multicast, got '" + d + "'");
    p.multicast = d == "multicast";
  }
  for_each_item(n, "partitions", [&](Map& w) {
    skein::Partition q;
    q.start_s = w.req<double>("start_s");
    q.end_s = w.req<double>("end_s");
    q.a = id_list(w, "a");
    q.b = id_list(w, "b");
    p.partitions.push_back(q);
  });
  n.read_bound(sc);
}

void parse_faults(Map& root, skein::Scenario* sc) {
  for_each_item(root, "faults", [&](Map& f) {
    skein::FaultEvent e;
    e.t_s = f.req<double>("t_s");
    e.vehicle = f.req<int>("lose");
    sc->faults.push_back(e);
  });
}

/// The sections whose every key sets one member.
void parse_flat(Map& root, skein::Scenario* sc, const char* section) {
  if (root.has(section)) Map(root.ctx(), root.node(section), section).read_bound(sc);
}

/// Points a semantic error at the line of the key it names.
[[noreturn]] void fail_semantic(const Ctx& ctx, const std::string& msg) {
  std::string key = msg.substr(0, msg.find(':'));
  const std::string rest = msg.size() > key.size() + 2 ? msg.substr(key.size() + 2) : msg;
  for (std::string k = key; !k.empty();) {
    const auto it = ctx.marks.find(k);
    if (it != ctx.marks.end()) ctx.fail(it->second, key, rest);
    const auto dot = k.rfind('.');
    k = dot == std::string::npos ? std::string() : k.substr(0, dot);
  }
  ctx.fail(YAML::Mark::null_mark(), key, rest);
}

}  // namespace

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

skein::Scenario parse_scenario(const std::string& text, const std::string& name) {
  Ctx ctx{name, {}, {}};
  YAML::Node doc;
  try {
    const std::vector<YAML::Node> docs = YAML::LoadAll(text);
    if (docs.size() > 1) {
      const auto second = text.find("\n---");
      YAML::Mark m;
      m.line = second == std::string::npos ? -1 : static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(second) + 1, '\n'));
      m.column = 0;
      ctx.fail(m, "", "a second YAML document: a scenario file holds one");
    }
    if (!docs.empty()) doc = docs.front();
  } catch (const YAML::Exception& e) {
    ctx.fail(e.mark, "", "YAML syntax: " + e.msg);
  }
  skein::Scenario sc;
  sc.source = name;
  sc.hash = fnv1a64(text);
  // What completion derives unless the file writes it (mission/completion.hpp).
  sc.authored.altitude_initial = sc.authored.turbulence_height = sc.authored.turn_radius = false;
  try {
    Map root(ctx, doc, "");
    sc.name = root.req<std::string>("name");
    const bool safe = !sc.name.empty() && sc.name.size() <= 64 && sc.name != "." && sc.name != ".." &&
                      std::all_of(sc.name.begin(), sc.name.end(), [](char c) {
                        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
                      });
    if (!safe)
      ctx.fail(doc["name"].Mark(), "name",
               "must be 1-64 letters, digits, '_', '-' or '.' (it names the output folder), got '" + sc.name + "'");
    root.opt("description", &sc.description);
    sc.duration_s = root.req<double>("duration_s");
    parse_flat(root, &sc, "timing");
    parse_vehicles(root, &sc);
    parse_formation(root, &sc);
    parse_path(root, &sc);
    parse_altitude(root, &sc);
    parse_events(root, &sc);
    parse_controller(root, &sc);
    parse_plant(root, &sc);
    parse_atmosphere(root, &sc);
    parse_sensors(root, &sc);
    parse_network(root, &sc);
    parse_dds(root, &sc);
    parse_faults(root, &sc);
    for (const char* section : {"avoidance", "safety", "criteria"}) parse_flat(root, &sc, section);
  } catch (const Ctx::BadValue&) {  // a required value of the wrong type: noted, nothing more to read
  }
  // The checks across keys judge the values as written: after a value was read on as the
  // nearest one inside its range, they would judge a repair (a follower "below the ground"
  // because its offset was clamped), so they wait until these errors are fixed.
  if (!ctx.errors.empty()) ctx.raise();
  try {
    skein::complete(&sc);
  } catch (const std::invalid_argument& e) {
    fail_semantic(ctx, e.what());
  }
  return sc;
}

skein::Scenario load_scenario(const std::string& path) {
  // Only a regular file of a bounded size is read (not a FIFO, a device or /dev/zero).
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) throw ScenarioError(path + ": cannot open the scenario file (no such file)");
  if (!std::filesystem::is_regular_file(st)) throw ScenarioError(path + ": not a regular file");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw ScenarioError(path + ": cannot read the scenario file's size");
  if (size > kMaxScenarioBytes)
    throw ScenarioError(path + ": " + std::to_string(size) + " bytes; a scenario file is at most " +
                        std::to_string(kMaxScenarioBytes) + " bytes");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot open the scenario file");
  std::string text(static_cast<size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  text.resize(static_cast<size_t>(in.gcount()));
  return parse_scenario(text, path);
}

std::optional<skein::Scenario> load_scenario_or_log(const std::string& path) {
  try {
    return load_scenario(path);
  } catch (const ScenarioError& e) {
    process::log("error: %s", e.what());
    return std::nullopt;
  }
}

}  // namespace skein::config
