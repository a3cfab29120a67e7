// `skein plot DIR`: the figures a reader of the study looks for, drawn by gnuplot from the
// run's CSV (columns by name), and an index.html laying them out beside the whole summary.
// The rules every figure follows (docs/figures.md):
//   - one colour (and dash) per vehicle id in every figure: a palette of 12, then dashes;
//   - a minimum axis span, so that micrometre wobble is drawn flat, not as ticks "10.00000";
//   - titles and legends are not gnuplot markup (no underscores read as subscripts);
//   - --with OTHER draws the other run dashed wherever both runs share a quantity;
//   - the closest-pair figures only when a pair comes within the caution radius, the
//     encounter figures only over the encounter, the link-age figure only in real time;
//   - a progress line per figure (gnuplot is run once per figure), and rows thinned to
//     about 4000 per curve so that long runs draw in seconds.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "launch.hpp"
#include "skein/monitor/timeseries.hpp"

namespace fs = std::filesystem;

namespace skein::cli {
namespace {

const std::vector<std::string>& vehicle_palette() {
  // 12 colours that stay apart for the common colour-vision deficiencies (after Tol's
  // "muted" and "bright" schemes).
  static const std::vector<std::string> p = {"#4477AA", "#EE6677", "#228833", "#CCBB44", "#66CCEE", "#AA3377",
                                             "#332288", "#117733", "#882255", "#DDCC77", "#44AA99", "#BBBBBB"};
  return p;
}

std::string vehicle_style(int id) {
  const auto& p = vehicle_palette();
  const std::size_t n = p.size();
  return "lc rgb '" + p[static_cast<std::size_t>(id) % n] + "' dt " + std::to_string(1 + static_cast<std::size_t>(id) / n);
}

/// The other run's curve (--with): the vehicle's colour, dotted, wide enough for the dots
/// to show the colour.
std::string other_style(int id) {
  const std::string s = vehicle_style(id);
  return s.substr(0, s.find(" dt")) + " lw 2 dt 3";
}

/// "_<name>" for a vehicle column of timeseries.csv, checked against its declaration
/// (monitor/timeseries.hpp): the figures name only columns the recorder writes.
std::string vcol(const char* name) {
  const std::string full = monitor::vehicle_column(0, name);
  return full.substr(full.find('_'));
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '\'') o += "&#39;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

/// A string inside a single-quoted gnuplot string.
std::string gp_quote(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '\'' ? std::string("''") : std::string(1, c);
  return o;
}


/// summary.json of a run (an empty object when there is none or it does not parse: the
/// figures then use their defaults).
nlohmann::json read_summary(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return nlohmann::json::object();
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  return j.is_object() ? j : nlohmann::json::object();
}

/// The number at a JSON pointer, or fallback (missing, null or not a number).
double number_at(const nlohmann::json& j, const char* pointer, double fallback) {
  const nlohmann::json::json_pointer ptr(pointer);
  return j.contains(ptr) && j.at(ptr).is_number() ? j.at(ptr).get<double>() : fallback;
}

/// The limit of a named criterion, or fallback.
double criterion_limit(const nlohmann::json& summary, const std::string& name, double fallback) {
  for (const auto& c : summary.value("criteria", nlohmann::json::array()))
    if (c.value("name", "") == name && c.contains("limit") && c["limit"].is_number()) return c["limit"].get<double>();
  return fallback;
}

/// The columns of timeseries.csv the figures need to size their axes (empty cell: NaN).
struct Columns {
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> data;
  std::size_t rows = 0;
  const std::vector<double>* get(const std::string& n) const {
    const auto it = data.find(n);
    return it == data.end() ? nullptr : &it->second;
  }
};

Columns read_columns(const fs::path& csv, std::vector<std::string> wanted) {
  // A column asked for twice (the leader in the closest pair, and as the leader) is read once.
  for (auto it = wanted.begin(); it != wanted.end();)
    it = std::find(wanted.begin(), it, *it) != it ? wanted.erase(it) : it + 1;
  Columns c;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<int> index;
  {
    std::stringstream ss(line);
    for (std::string h; std::getline(ss, h, ',');) c.names.push_back(h);
  }
  for (const std::string& w : wanted) {
    const auto it = std::find(c.names.begin(), c.names.end(), w);
    index.push_back(it == c.names.end() ? -1 : static_cast<int>(it - c.names.begin()));
    c.data[w];
  }
  std::vector<std::string> cells;
  while (std::getline(in, line)) {
    cells.clear();
    std::size_t at = 0;
    for (;;) {
      const std::size_t comma = line.find(',', at);
      cells.push_back(line.substr(at, comma == std::string::npos ? std::string::npos : comma - at));
      if (comma == std::string::npos) break;
      at = comma + 1;
    }
    for (std::size_t i = 0; i < wanted.size(); ++i) {
      const int j = index[i];
      const bool has = j >= 0 && static_cast<std::size_t>(j) < cells.size() && !cells[static_cast<std::size_t>(j)].empty();
      c.data[wanted[i]].push_back(has ? std::strtod(cells[static_cast<std::size_t>(j)].c_str(), nullptr)
                                      : std::numeric_limits<double>::quiet_NaN());
    }
    ++c.rows;
  }
  return c;
}

/// "[lo:hi]" holding every finite value of the series (times scale), at least min_span
/// wide (centred).
std::string range_of(const std::vector<const std::vector<double>*>& series, double min_span, double scale = 1.0) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* s : series)
    if (s)
      for (double x : *s)
        if (const double v = x * scale; std::isfinite(v)) {
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
  if (!std::isfinite(lo)) return "[*:*]";
  if (hi - lo < min_span) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.5 * min_span;
    hi = mid + 0.5 * min_span;
  } else {
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
  }
  char b[96];
  std::snprintf(b, sizeof b, "[%.6g:%.6g]", lo, hi);
  return b;
}

struct Figure {
  std::string file, title, script;
};


/// A run folder as the figures see it: its vehicles and followers (timeseries.csv's
/// header), its summary, what sizes the axes, the run to compare with, and the figures so far.
struct PlotRun {
  fs::path dir, csv, other;
  std::string header;
  std::vector<int> vehicles, followers;
  nlohmann::json summary;
  double min_sep = 1.0, caution = 3.0, closest = 0.0;
  bool link = false, avoidance = false, pair = false;
  int pa = -1, pb = -1;
  std::string with, with_name, ev, preamble;
  std::string compared;  // what the page says of the --with run: its folder, scenario and what differs
  Columns cols;
  std::vector<Figure> figs;

  /// One series per vehicle of a declared vehicle column (null where the run has none).
  std::vector<const std::vector<double>*> series(const char* name) const {
    std::vector<const std::vector<double>*> s;
    for (int v : vehicles) s.push_back(cols.get(monitor::vehicle_column(v, name)));
    return s;
  }
  /// One curve per vehicle; each column spec is a gnuplot expression in which '@' stands
  /// for the vehicle's column prefix (v<ID>). With --with, the other run's curves dashed.
  std::string per_vehicle(std::initializer_list<std::string> spec, bool both = true) const;
  std::string vehicle_plot(const std::string& y, const std::string& scale = "") const {
    return per_vehicle({"column('t_s')", "column('@" + y + "')" + scale});
  }
  void figure(const std::string& file, const std::string& title, const std::string& body) {
    figs.push_back({file, title, "set output '" + gp_quote((dir / file).string()) + "'\n" + body + "\n"});
  }
  // Faults: where a vehicle was lost or came back and where the lead changed, a dotted
  // line and a label on every figure over the whole flight's time; a split (more than one
  // leader at once) shaded. Each vehicle's legend says what became of it.
  std::string marks;
  std::map<int, std::string> fate;  // by id: ", lost at 16 s", ", leads from 16.5 s"
  std::set<int> gone;                // lost or killed, by id
  double period_s = 0.02;            // the control period (summary.json: duration over steps)
  void timed_figure(const std::string& file, const std::string& title, const std::string& body) {
    figure(file, title, marks + body + (marks.empty() ? "" : "\nunset arrow\nunset label\nunset object"));
  }
  bool lost(int id) const { return gone.count(id) > 0; }
  std::string legend(int id, bool first) const {
    const auto f = fate.find(id);
    return (first ? "leader " : "") + std::to_string(id) + (f == fate.end() ? "" : f->second);
  }
};

std::string PlotRun::per_vehicle(std::initializer_list<std::string> spec, bool both) const {
  std::ostringstream p;
  for (const bool mine : {true, false}) {
    if (!mine && (with.empty() || !both)) break;
    for (size_t i = 0; i < vehicles.size(); ++i) {
      const std::string v = "v" + std::to_string(vehicles[i]);
      p << (mine && i == 0 ? "" : ", ") << (mine ? "data" : "other") << ev << " using ";
      size_t c = 0;
      for (std::string col : spec) {
        for (size_t at; (at = col.find('@')) != std::string::npos;) col.replace(at, 1, v);
        p << (c++ ? ":" : "") << "(" << col << ")";
      }
      const std::string style = vehicle_style(vehicles[i]);
      p << " with lines " << (mine ? "lw 1.5 " + style : other_style(vehicles[i]))
        << " title '" << (mine ? "" : with_name + ": ") << legend(vehicles[i], i == 0) << "'";
    }
  }
  return p.str();
}

/// The run's faults (summary.json "faults") as marks on the time axes and notes in legends.
void fault_marks(PlotRun* r) {
  if (!r->summary.contains("faults") || !r->summary["faults"].is_array()) return;
  std::ostringstream m;
  m.precision(4);
  int marked = 0;  // labels close in time would overprint: each a little lower than the last
  auto mark = [&](double t, const std::string& text, const char* colour) {
    m << "set arrow from " << t << ", graph 0 to " << t << ", graph 1 nohead dt 3 lw 1 lc rgb '" << colour << "' front\n"
      << "set label '" << gp_quote(text) << "' at " << t << ", graph " << 0.98 - 0.12 * (marked++ % 4)
      << " rotate by 90 right offset -0.8,0 font ',8' tc rgb '" << colour << "' front\n";
  };
  auto seconds = [](double t) {
    std::ostringstream o;
    o.precision(4);
    o << t;
    return o.str();
  };
  for (const auto& f : r->summary["faults"]) {
    const std::string kind = f.value("kind", "");
    const double t = f.contains("t_s") && f["t_s"].is_number() ? f["t_s"].get<double>()
                     : f.contains("last_seen_t_s") && f["last_seen_t_s"].is_number() ? f["last_seen_t_s"].get<double>()
                                                                                      : std::nan("");
    if (!std::isfinite(t)) continue;
    if (kind == "vehicle_lost") {
      const int id = f.value("id", -1);
      mark(t, std::to_string(id) + (f.value("intended", false) ? " killed" : " lost"), "#B00000");
      r->fate[id] += (f.value("intended", false) ? ", killed at " : ", lost at ") + seconds(t) + " s";
      r->gone.insert(id);
    } else if (kind == "vehicle_rejoined") {
      const int id = f.value("id", -1);
      mark(t, std::to_string(id) + " back", "#006000");
      r->fate[id] += ", back at " + seconds(t) + " s";
    } else if (kind == "leader_change") {
      const int to = f.value("to", -1);
      mark(t, std::to_string(to) + " leads", "#404040");
      r->fate[to] += ", leads from " + seconds(t) + " s";
    } else if (kind == "leaders_at_once") {
      const double until = f.contains("until_t_s") && f["until_t_s"].is_number() ? f["until_t_s"].get<double>() : t;
      m << "set object rect from " << t << ", graph 0 to " << until << ", graph 1 fc rgb '#F4C0C0' fs solid 0.35 noborder behind\n";
      m << "set label 'two leaders' at " << 0.5 * (t + until) << ", graph 0.03 center font ',8' tc rgb '#B00000' front\n";
    }
  }
  r->marks = m.str();
}

/// Reads what the figures need of a run folder into *r; the exit status when it cannot.
std::optional<int> open_run(const std::string& dir, const std::string& with, PlotRun* r) {
  r->dir = dir;
  r->csv = r->dir / "timeseries.csv";
  const fs::path& d = r->dir;
  const fs::path& csv = r->csv;
  std::ifstream probe(csv);
  if (!probe || !std::getline(probe, r->header)) {
    std::cerr << "error: " << csv.string() << ": no run here (need timeseries.csv)\n";
    return 2;
  }
  probe.close();
  r->vehicles = monitor::vehicle_ids(r->header);
  r->followers = monitor::follower_ids(r->header);
  if (r->vehicles.empty()) {
    std::cerr << "error: " << csv.string() << ": no vehicle columns (v<ID>_x_m)\n";
    return 2;
  }
  r->summary = read_summary(d / "summary.json");
  const nlohmann::json& summary = r->summary;
  r->min_sep = criterion_limit(summary, "min_separation_m", 1.0);
  const std::string mode = summary.contains("link") && summary["link"].is_object() ? summary["link"].value("mode", "") : "";
  r->link = fs::exists(d / "link.csv") && mode == "realtime";  // lockstep ages are waiting, not lag
  const nlohmann::json::json_pointer enabled("/metrics/avoidance/enabled");
  r->avoidance = summary.contains(enabled) && summary.at(enabled).is_boolean() && summary.at(enabled).get<bool>();
  r->pa = static_cast<int>(number_at(summary, "/metrics/min_separation_pair/0", -1));
  r->pb = static_cast<int>(number_at(summary, "/metrics/min_separation_pair/1", -1));
  r->closest = number_at(summary, "/metrics/min_separation_m", std::numeric_limits<double>::infinity());
  r->caution = number_at(summary, "/metrics/avoidance/caution_radius_m", 3.0);
  r->pair = r->pa >= 0 && r->pb >= 0 && r->closest <= r->caution;  // an encounter, not a formation's spacing
  r->with = with;
  r->other = with.empty() ? fs::path() : fs::path(with) / "timeseries.csv";
  if (!with.empty() && !fs::exists(r->other)) {
    std::cerr << "error: " << r->other.string() << ": no run to compare with\n";
    return 2;
  }
  r->with_name = with.empty() ? "" : gp_quote(fs::path(with).filename().string());
  if (!with.empty()) {
    // Another scenario, or other vehicles, can be compared, but never without a word: the
    // page and the console say what differs, and which vehicles only one run has.
    const nlohmann::json theirs = read_summary(fs::path(with) / "summary.json");
    std::ifstream other_csv(r->other);
    std::string other_header;
    std::getline(other_csv, other_header);
    const std::vector<int> their_vehicles = monitor::vehicle_ids(other_header);
    const std::string mine_name = summary.value("scenario", "?"), their_name = theirs.value("scenario", "?");
    std::vector<std::string> differs;
    if (mine_name != their_name)
      differs.push_back("it flew scenario " + their_name + ", this run " + mine_name);
    else if (summary.value("scenario_hash", "") != theirs.value("scenario_hash", ""))
      differs.push_back("its scenario file differs (hash " + theirs.value("scenario_hash", "?") + ")");
    std::string only_theirs, only_mine;
    for (int v : their_vehicles)
      if (std::find(r->vehicles.begin(), r->vehicles.end(), v) == r->vehicles.end()) only_theirs += " " + std::to_string(v);
    for (int v : r->vehicles)
      if (std::find(their_vehicles.begin(), their_vehicles.end(), v) == their_vehicles.end()) only_mine += " " + std::to_string(v);
    if (!only_theirs.empty()) differs.push_back("its vehicles" + only_theirs + " are not drawn (this run has none such)");
    if (!only_mine.empty()) differs.push_back("it has no vehicles" + only_mine);
    for (const std::string& what : differs) std::cerr << "warning: --with " << with << ": " << what << "\n";
    r->compared = "Compared with " + with + " (" + their_name + ", " + std::to_string(their_vehicles.size()) +
                  " vehicles), drawn dotted" + (differs.empty() ? "" : "; ");
    for (size_t i = 0; i < differs.size(); ++i) r->compared += (i ? "; " : "") + differs[i];
    r->compared += ".";
  }

  // What sizes the axes.
  std::vector<std::string> wanted = {"t_s", "alt_ref_m"};
  for (int v : r->vehicles)
    for (const char* c : {"x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "link_latency_s"})
      wanted.push_back(monitor::vehicle_column(v, c));
  r->cols = read_columns(csv, wanted);
  const std::size_t every = std::max<std::size_t>(1, (r->cols.rows + 3999) / 4000);
  r->preamble =
      "set datafile separator ','\nset datafile columnheaders\nset datafile missing ''\n"
      "set terminal pngcairo noenhanced size 1000,700 font ',10'\nset grid\nset key outside right\n"
      "data = '" + gp_quote(csv.string()) + "'\nother = '" + gp_quote(r->other.string()) + "'\n";
  r->ev = " every " + std::to_string(every);
  r->period_s = number_at(summary, "/duration_s", 0.0) / std::max(1.0, number_at(summary, "/steps", 2.0) - 1.0);
  fault_marks(r);
  return std::nullopt;
}

/// Where they flew: the top view, 3-D, altitude.
void flight_figures(PlotRun& r) {
  const std::string& ev = r.ev;
  // Top view, equal scales: where the formation flew. Neither axis spans less than 0.4 of
  // the other's flown span (a third of it once range_of has padded that by 5 % a side), so a
  // long straight flight is not drawn as a thin strip.
  {
    auto span = [](const std::vector<const std::vector<double>*>& ss) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const auto* s : ss)
        if (s)
          for (double x : *s)
            if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
      return std::isfinite(lo) ? hi - lo : 0.0;
    };
    const auto xs = r.series("x_m"), ys = r.series("y_m");
    const double sx = span(xs), sy = span(ys);
    // A lost vehicle is drawn again on top, wider, and crossed where it was last: an heir
    // that flies on along its path would hide its track.
    std::ostringstream lost;
    for (size_t i = 0; i < r.vehicles.size(); ++i) {
      const int id = r.vehicles[i];
      if (!r.lost(id)) continue;
      double lx = std::nan(""), ly = std::nan("");
      for (size_t k = 0; xs[i] && ys[i] && k < xs[i]->size(); ++k)
        if (std::isfinite((*xs[i])[k]) && std::isfinite((*ys[i])[k])) lx = (*xs[i])[k], ly = (*ys[i])[k];
      if (!std::isfinite(lx)) continue;
      const std::string v = "v" + std::to_string(id);
      lost << ", data" << r.ev << " using (column('" << v << "_x_m')):(column('" << v << "_y_m')) with lines lw 3 "
           << vehicle_style(id) << " notitle, '+' using (" << lx << "):(" << ly << ") every ::0::0 with points pt 2 ps 2.5 lw 2 "
           << vehicle_style(id) << " title '" << id << " last seen'";
    }
    // Equal scales leave a wide flight a strip of a 1000 x 700 page: the page's height
    // follows the flight's shape instead (the legend takes a quarter of its width).
    const std::string xr = range_of(xs, std::max(2.0, 0.4 * sy)), yr = range_of(ys, std::max(2.0, 0.4 * sx));
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    std::sscanf(xr.c_str(), "[%lf:%lf]", &x0, &x1);
    std::sscanf(yr.c_str(), "[%lf:%lf]", &y0, &y1);
    const int height = static_cast<int>(std::clamp(160.0 + 720.0 * (y1 - y0) / std::max(1e-9, x1 - x0), 420.0, 1000.0));
    r.figure("topview.png", "Top view of every vehicle's trajectory",
           "set terminal pngcairo noenhanced size 1000," + std::to_string(height) + " font ',10'\n"
           "set title 'Top view'\nset xlabel 'x_W (m, east)'\nset ylabel 'y_W (m, north)'\nset size ratio -1\nset xrange " +
               xr + "\nset yrange " + yr + "\nplot " + r.per_vehicle({"column('@_x_m')", "column('@_y_m')"}) + lost.str() +
               "\nset terminal pngcairo noenhanced size 1000,700 font ',10'");
  }
  // 3-D, with the height axis at least 2 m: a level flight is drawn level.
  const std::string zr = range_of(r.series("z_m"), 2.0);
  // The horizontal axes end where the flight does (no tick beyond it) and their labels are
  // pushed off the axes, so that the labels at the corner where x and y meet do not overprint.
  std::ostringstream lost3d;
  for (int id : r.vehicles)
    if (r.lost(id))
      lost3d << ", data" << r.ev << " using (column('v" << id << "_x_m')):(column('v" << id << "_y_m')):(column('v" << id
             << "_z_m')) with lines lw 3 " << vehicle_style(id) << " notitle";
  r.figure("trajectory3d.png", "Trajectories in 3-D",
         "set title 'Trajectories in 3-D'\nset xlabel 'x (m)' offset 0,-1\nset ylabel 'y (m)' offset 1,-1\n"
         "set zlabel 'z (m)' rotate parallel offset 2\nset autoscale xfix\nset autoscale yfix\n"
         "set xtics offset -0.5,-0.6\nset ytics offset 0.8,-0.4\n"
         "set format z '%g'\nset zrange " + zr + "\nset ticslevel 0\nset view 60,30\nsplot " +
             r.per_vehicle({"column('@_x_m')", "column('@_y_m')", "column('@_z_m')"}, false) + lost3d.str());
  // Altitude, at least 2 m of axis.
  std::vector<const std::vector<double>*> alt = r.series("z_m");
  alt.push_back(r.cols.get("alt_ref_m"));
  r.timed_figure("altitude.png", "Altitude of every vehicle and the leader's reference",
         "set title 'Altitude'\nset xlabel 't (s)'\nset ylabel 'z (m)'\nset format y '%g'\nset yrange " + range_of(alt, 2.0) +
             "\nplot " + r.vehicle_plot(vcol("z_m")) + ", data" + ev +
             " using 't_s':'alt_ref_m' with lines dt 2 lc rgb 'black' title 'reference'");
}

/// How well they held the formation and apart: formation error, separation.
void formation_figures(PlotRun& r) {
  const std::vector<int>& followers = r.followers;
  const std::string& with = r.with;
  const std::string& with_name = r.with_name;
  const std::string& ev = r.ev;
  const double min_sep = r.min_sep;
  // Formation error, each follower in its vehicle's colour; the first drawn widest, so that
  // followers with the same error (a symmetric pattern) are not hidden under the last one.
  {
    std::ostringstream p;
    for (const bool mine : {true, false}) {
      if (!mine && with.empty()) break;
      for (size_t i = 0; i < followers.size(); ++i) {
        const std::string f = monitor::follower_column(followers[i], "err_m");
        const std::string style = vehicle_style(followers[i]);
        char lw[32];
        std::snprintf(lw, sizeof lw, "lw %.2g ", 1.0 + 2.5 * static_cast<double>(followers.size() - 1 - i) /
                                                       static_cast<double>(std::max<size_t>(1, followers.size() - 1)));
        p << (mine && i == 0 ? "" : ", ") << (mine ? "data" : "other") << ev << " using 't_s':(column('" << f
          << "') > 1e-6 ? column('" << f << "') : 1e-6) with lines " << (mine ? lw : "")
          << (mine ? style : other_style(followers[i])) << " title '"
          << (mine ? "" : with_name + ": ") << "follower " << r.legend(followers[i], false) << "'";
      }
    }
    if (!followers.empty())
      r.timed_figure("formation_error.png", "Formation error of each follower (log scale)",
             "set title 'Formation error (from true states)'\nset xlabel 't (s)'\nset ylabel '|e_i| (m)'\nset logscale y\n"
             "set format y '%g'\nplot " + p.str());
  }
  // Separation.
  r.timed_figure("separation.png", "Minimum separation between any two vehicles",
         "set title 'Minimum pairwise separation'\nset xlabel 't (s)'\nset ylabel 'distance (m)'\nset yrange [0:*]\nplot data" +
             ev + " using 't_s':'min_sep_m' with lines lw 1.5 lc rgb 'black' title 'min separation'" +
             (with.empty() ? "" : ", other" + ev + " using 't_s':'min_sep_m' with lines dt 3 lc rgb 'gray40' title '" +
                                      with_name + "'") +
             ", " + std::to_string(min_sep) + " with lines dt 2 lc rgb 'red' title 'limit'");
}

/// Roll and pitch.
void attitude_figures(PlotRun& r) {
  // Attitude, at least 1 degree of axis.
  const std::string roll_r = range_of(r.series("roll_rad"), 1.0, 180.0 / M_PI),
                    pitch_r = range_of(r.series("pitch_rad"), 1.0, 180.0 / M_PI);
  r.timed_figure("attitude.png", "Roll and pitch of every vehicle",
         "set multiplot layout 2,1 title 'Attitude'\nset xlabel 't (s)'\nset title 'roll'\nset ylabel 'deg'\nset yrange " +
             roll_r + "\nplot " + r.vehicle_plot(vcol("roll_rad"), "*180/pi") + "\nset title 'pitch'\nset yrange " + pitch_r +
             "\nplot " + r.vehicle_plot(vcol("pitch_rad"), "*180/pi") + "\nunset multiplot");
}

/// What the safety filter changed, and the samples' age at the monitor (real time).
void filter_and_link_figures(PlotRun& r) {
  const fs::path& d = r.dir;
  const std::vector<int>& vehicles = r.vehicles;
  const nlohmann::json& summary = r.summary;
  const std::string& ev = r.ev;
  const std::string& header = r.header;
  const bool link = r.link;
  // The safety filter's cost: how much it changed each vehicle's command, when it did.
  bool filtered = false;
  std::ostringstream integrated;  // the change integrated over the flight, per vehicle it changed
  if (summary.contains(nlohmann::json::json_pointer("/metrics/safety/vehicles")))
    for (const auto& v : summary.at(nlohmann::json::json_pointer("/metrics/safety/vehicles"))) {
      const bool changed = v.contains("active_s") && v["active_s"].is_number() && v["active_s"].get<double>() > 0;
      filtered = filtered || changed;
      if (changed && v.contains("impulse_mps") && v["impulse_mps"].is_number())
        integrated << (integrated.tellp() > 0 ? ", " : "") << "vehicle " << v.value("id", -1) << " "
                   << v["impulse_mps"].get<double>() << " m/s";
    }
  if (filtered && header.find(vcol("safety_change_mps2")) != std::string::npos)
    r.timed_figure("safety.png", "How much the safety filter changed each vehicle's commanded acceleration" +
                               (integrated.tellp() > 0 ? " (integrated over the flight: " + integrated.str() + ")" : std::string()),
           "set title 'Safety filter: |u - u^| (0 where the command passed unchanged)'\nset xlabel 't (s)'\n"
           "set ylabel 'change (m/s^2)'\nset yrange [0:*]\nplot " + r.vehicle_plot(vcol("safety_change_mps2")));
  if (link) {
    std::ostringstream p;
    for (size_t i = 0; i < vehicles.size(); ++i)
      p << (i ? ", " : "") << "'" << gp_quote((d / "link.csv").string()) << "'" << ev << " using 't_s':'v" << vehicles[i]
        << "_age_s' with lines " << vehicle_style(vehicles[i]) << " title '" << vehicles[i] << "'";
    r.timed_figure("link.png", "Age of each vehicle's latest state sample at the monitor (wall clock)",
           "set title 'Age of each vehicle''s latest sample at the monitor'\nset xlabel 't (s)'\n"
           "set ylabel 'age (s, wall clock)'\nset logscale y\nplot " + p.str());
  }
}

/// What the network did, as the vehicles measured it and flew it: each follower's latency
/// on its leader's link (the margin its link estimator keeps, link.hpp), and each vehicle's
/// mode. The monitor's own sample age (link.png) is a real-time run's lag at the monitor,
/// not what the vehicles lived with.
void network_figures(PlotRun& r) {
  bool delayed = false;
  for (const auto* s : r.series("link_latency_s"))
    if (s) delayed = delayed || std::any_of(s->begin(), s->end(), [](double x) { return x > 0.0; });
  if (delayed)
    r.timed_figure("latency.png", "Link latency each follower measured on its leader's reference link",
             "set title 'Link latency measured by each follower (its reference link''s margin)'\nset xlabel 't (s)'\n"
             "set ylabel 'latency (s)'\nset yrange [0:*]\nplot " +
                 r.per_vehicle({"column('t_s')", "column('@_link_latency_s')"}, false));
  // Modes: drawn when the followers spent more than their first control period off
  // tracking (every follower hovers at step 0, before the first reference). Each vehicle a
  // little above the last, so that vehicles in one mode stay apart.
  double off_tracking_s = 0.0;
  for (const char* m : {"/metrics/mode_time_s/extrapolating", "/metrics/mode_time_s/hover"})
    off_tracking_s += number_at(r.summary, m, 0.0);
  if (off_tracking_s > r.period_s + 1e-9 && r.header.find(vcol("mode")) != std::string::npos) {
    std::ostringstream p, title;
    const double lift = 0.5 / static_cast<double>(std::max<std::size_t>(1, r.vehicles.size()));
    for (size_t i = 0; i < r.vehicles.size(); ++i)
      p << (i ? ", " : "") << "data" << r.ev << " using 't_s':(mode(strcol('v" << r.vehicles[i] << "_mode')) + "
        << lift * static_cast<double>(i) << ") with steps lw 1.5 " << vehicle_style(r.vehicles[i]) << " title '"
        << r.legend(r.vehicles[i], i == 0) << "'";
    title.precision(3);
    title << "set title 'Mode of each vehicle (followers off tracking " << off_tracking_s << " s each, on average)'\n";
    r.timed_figure("modes.png", "Each vehicle's mode: tracking its reference, extrapolating a stale one, or hovering",
             title.str() + "set xlabel 't (s)'\nmode(s) = s eq 'hover' ? 2 : (s eq 'extrapolating' ? 1 : 0)\n"
                           "set ytics ('tracking' 0, 'extrapolating' 1, 'hover' 2)\nset yrange [-0.2:2.7]\nplot " + p.str());
  }
}

/// The closest pair within the caution radius: distance, geometry, paths.
void encounter_figures(PlotRun& r) {
  const fs::path& csv = r.csv;
  const std::vector<int>& vehicles = r.vehicles;
  const nlohmann::json& summary = r.summary;
  const std::string& with = r.with;
  const std::string& with_name = r.with_name;
  const std::string& ev = r.ev;
  const bool pair = r.pair, avoidance = r.avoidance;
  const int pa = r.pa, pb = r.pb;
  const double min_sep = r.min_sep, caution = r.caution;
  if (pair) {
    // The closest pair within the caution radius: their distance against the safe radius,
    // the encounter's geometry, and their paths relative to the leader, zoomed on it.
    const std::string A = "v" + std::to_string(pa), B = "v" + std::to_string(pb), L = "v" + std::to_string(vehicles.front());
    const double safe = avoidance ? number_at(summary, "/metrics/avoidance/safe_radius_m", min_sep) : min_sep;
    const Columns pc = read_columns(csv, {"t_s", A + "_x_m", A + "_y_m", B + "_x_m", B + "_y_m", L + "_x_m", L + "_y_m"});
    const auto& t = pc.data.at("t_s");
    double t0 = std::numeric_limits<double>::infinity(), t1 = -t0;
    std::vector<double> rx, ry;  // the pair relative to the leader, during the encounter
    for (std::size_t i = 0; i < pc.rows; ++i) {
      const double dx = pc.data.at(B + "_x_m")[i] - pc.data.at(A + "_x_m")[i];
      const double dy = pc.data.at(B + "_y_m")[i] - pc.data.at(A + "_y_m")[i];
      if (!(std::hypot(dx, dy) <= caution)) continue;
      t0 = std::min(t0, t[i]);
      t1 = std::max(t1, t[i]);
      for (const std::string& v : {A, B}) {
        rx.push_back(pc.data.at(v + "_x_m")[i] - pc.data.at(L + "_x_m")[i]);
        ry.push_back(pc.data.at(v + "_y_m")[i] - pc.data.at(L + "_y_m")[i]);
      }
    }
    char window[96];
    std::snprintf(window, sizeof window, "[%.6g:%.6g]", t0 - 2.0, t1 + 2.0);
    const std::string rho = "rho(x) = sqrt((column('" + B + "_x_m') - column('" + A + "_x_m'))**2 + (column('" + B +
                            "_y_m') - column('" + A + "_y_m'))**2)\n";
    r.figure("pair.png", "Distance between the closest pair over time, with the safe radius",
           rho + "set title 'Closest pair: vehicles " + std::to_string(pa) + " and " + std::to_string(pb) +
               "'\nset xlabel 't (s)'\nset ylabel 'distance (m)'\nset yrange [0:*]\nplot data" + ev +
               " using 't_s':(rho(0)) with lines lw 1.5 lc rgb 'black' title 'this run'" +
               (with.empty() ? "" : ", other" + ev + " using 't_s':(rho(0)) with lines dt 3 lc rgb 'gray40' title '" +
                                        with_name + "'") +
               ", " + std::to_string(safe) + " with lines dt 2 lc rgb 'red' title 'safe radius', " +
               std::to_string(caution) + " with lines dt 4 lc rgb 'orange' title 'caution radius'");
    if (avoidance) {
      // lambda: angle from the LOS (A to B) to A's velocity relative to B; beta: cone half-angle.
      const std::string lam = "lam(x) = (rx = column('" + B + "_x_m') - column('" + A + "_x_m'), ry = column('" + B +
                              "_y_m') - column('" + A + "_y_m'), Vx = column('" + A + "_vx_mps') - column('" + B +
                              "_vx_mps'), Vy = column('" + A + "_vy_mps') - column('" + B +
                              "_vy_mps'), atan2(rx*Vy - ry*Vx, rx*Vx + ry*Vy) * 180/pi)\n";
      const std::string c = std::to_string(caution), s = std::to_string(safe);
      char shown[32];  // the title's number as a person writes it (3 m, not 3.000000 m)
      std::snprintf(shown, sizeof shown, "%g", caution);
      r.figure("angles.png", "LOS-to-relative-velocity angle against the collision cone, over the encounter",
             rho + lam + "set title 'Encounter of vehicles " + std::to_string(pa) + " and " + std::to_string(pb) +
                 " within the caution radius (" + shown + " m)'\nset xlabel 't (s)'\nset xrange " + window +
                 "\nset ylabel 'angle (deg)'\nplot data using 't_s':(rho(0) <= " + c +
                 " ? lam(0) : NaN) with lines lw 1.5 lc rgb 'black' title 'lambda (LOS to relative velocity)', "
                 "data using 't_s':(rho(0) <= " + c + " ? asin(" + s + "/rho(0) < 1 ? " + s +
                 "/rho(0) : 1)*180/pi : NaN) with lines dt 2 lc rgb 'red' title '+beta (cone)', data using 't_s':(rho(0) <= " +
                 c + " ? -asin(" + s + "/rho(0) < 1 ? " + s + "/rho(0) : 1)*180/pi : NaN) with lines dt 2 lc rgb 'red' title '-beta'");
    }
    // Paths relative to the leader, on equal axes around the encounter.
    std::vector<const std::vector<double>*> xs = {&rx}, ys = {&ry};
    std::string xr = range_of(xs, 2.0), yr = range_of(ys, 2.0);
    {  // equal spans, so that the geometry is not squashed
      double x0, x1, y0, y1;
      std::sscanf(xr.c_str(), "[%lf:%lf]", &x0, &x1);
      std::sscanf(yr.c_str(), "[%lf:%lf]", &y0, &y1);
      const double span = std::max(x1 - x0, y1 - y0), cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
      char b[128];
      std::snprintf(b, sizeof b, "[%.6g:%.6g]", cx - span / 2, cx + span / 2);
      xr = b;
      std::snprintf(b, sizeof b, "[%.6g:%.6g]", cy - span / 2, cy + span / 2);
      yr = b;
    }
    std::ostringstream p;
    for (const std::string& v : {A, B}) {
      const int id = std::stoi(v.substr(1));
      auto rel = [&](const std::string& src) {
        return src + " using (column('" + v + "_x_m') - column('" + L + "_x_m')):(column('" + v + "_y_m') - column('" + L +
               "_y_m'))";
      };
      const std::string style = vehicle_style(id);
      // Dots a second apart too: a vehicle that holds still relative to the leader is a line
      // of no length, and would not be drawn at all.
      p << (v == A ? "" : ", ") << rel("data") << " with lines lw 1.5 " << style << " title 'vehicle " << id << "', "
        << rel("data every " + std::to_string(std::max(1L, std::lround(1.0 / r.period_s)))) << " with points pt 7 ps 0.6 "
        << style << " notitle";
      if (!with.empty())
        p << ", " << rel("other") << " with lines " << other_style(id) << " title '" << with_name
          << ": vehicle " << id << "'";
    }
    r.figure("pair_paths.png", "The closest pair's paths relative to the leader, around the encounter",
           "set title 'Vehicles " + std::to_string(pa) + " and " + std::to_string(pb) + " relative to the leader" +
               (with.empty() ? std::string() : ": this run (solid), " + with_name + " (dotted)") +
               "'\nset xlabel 'x - x(leader) (m)'\nset ylabel 'y - y(leader) (m)'\nset size ratio -1\nset xrange " + xr +
               "\nset yrange " + yr + "\nplot " + p.str());
  }
}

/// Each figure by its own gnuplot run, with a progress line; all of them in plots.gp.
int render(const PlotRun& r, bool quiet) {
  const fs::path& d = r.dir;
  const std::vector<Figure>& figs = r.figs;
  const std::string& preamble = r.preamble;
  std::ofstream(d / "plots.gp") << preamble;
  for (std::size_t i = 0; i < figs.size(); ++i) {
    if (!quiet) std::fprintf(stderr, "plot: %zu/%zu %s\n", i + 1, figs.size(), figs[i].file.c_str());
    const fs::path script = d / ("plot-" + figs[i].file + ".gp");
    std::ofstream(script) << preamble << figs[i].script;
    std::ofstream(d / "plots.gp", std::ios::app) << "\n# " << figs[i].file << "\n" << figs[i].script;
    const std::string cmd = "gnuplot '" + script.string() + "' 2>> '" + (d / "plots.log").string() + "'";
    const int rc = std::system(cmd.c_str());
    fs::remove(script);
    if (rc != 0) {
      std::cerr << "error: gnuplot failed on " << figs[i].file << " (" << (d / "plots.log").string() << "):\n"
                << read_text(d / "plots.log");
      return 3;
    }
  }
  return 0;
}

/// index.html: the figures in a grid, the whole summary, and what made the run.
void write_index(const PlotRun& r) {
  const fs::path& d = r.dir;
  const nlohmann::json& summary = r.summary;
  const nlohmann::json made = summary.value("run", nlohmann::json::object());
  std::ofstream html(d / "index.html");
  html << "<!doctype html><html><head><meta charset='utf-8'><title>skein run " << html_escape(d.filename().string())
       << "</title><style>body{font-family:sans-serif;margin:2em}"
          ".grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(480px,1fr));gap:1em}"
          "figure{margin:0}img{width:100%}pre{background:#f4f4f4;padding:1em;white-space:pre-wrap}"
          "details{margin:1em 0}</style></head><body>"
       << "<h1>" << html_escape(made.value("program", std::string("skein"))) << ": " << html_escape(d.string()) << "</h1>";
  if (!made.empty())
    html << "<p>Made by <code>" << html_escape(made.value("program", "?")) << "</code> (" << html_escape(made.value("version", "?"))
         << ") on " << html_escape(made.value("host", "?")) << " at " << html_escape(made.value("start_utc", "?"))
         << ":<br><code>" << html_escape(made.value("command", "?")) << "</code></p>";
  if (!r.compared.empty()) html << "<p>" << html_escape(r.compared) << "</p>";
  html << "<pre>" << html_escape(read_text(d / "summary.txt")) << "</pre><div class='grid'>";
  for (const auto& f : r.figs)
    html << "<figure><img src='" << html_escape(f.file) << "' alt='" << html_escape(f.title) << "'><figcaption>"
         << html_escape(f.title) << "</figcaption></figure>";
  html << "</div><details><summary>summary.json</summary><pre>" << html_escape(summary.dump(2)) << "</pre></details>"
       << "</body></html>\n";
}

}  // namespace

int plot_run(const std::string& dir, bool quiet, const std::string& with) {
  PlotRun r;
  if (const std::optional<int> rc = open_run(dir, with, &r)) return *rc;
  flight_figures(r);
  formation_figures(r);
  attitude_figures(r);
  filter_and_link_figures(r);
  network_figures(r);
  encounter_figures(r);
  if (const int rc = render(r, quiet); rc != 0) return rc;
  write_index(r);
  if (!quiet) std::cout << "figures: " << (r.dir / "index.html").string() << "\n";
  return 0;
}

}  // namespace skein::cli
