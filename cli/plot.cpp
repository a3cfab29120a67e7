// `skein plot DIR`: the figures a reader of the study looks for, drawn by gnuplot from the
// run's CSV (columns by name), and an index.html showing them beside the summary.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "launch.hpp"

namespace fs = std::filesystem;

namespace skein::cli {
namespace {

std::vector<int> ids_matching(const std::string& header, const std::regex& re) {
  std::vector<int> ids;
  std::stringstream ss(header);
  for (std::string col; std::getline(ss, col, ',');) {
    std::smatch m;
    if (std::regex_match(col, m, re)) ids.push_back(std::stoi(m[1]));
  }
  return ids;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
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

struct Figure {
  std::string file, title;
};

}  // namespace

int plot_run(const std::string& dir, bool quiet, const std::string& with) {
  const fs::path d(dir), csv = d / "timeseries.csv";
  std::ifstream in(csv);
  std::string header;
  if (!in || !std::getline(in, header)) {
    std::cerr << "error: " << csv.string() << ": no run here (need timeseries.csv)\n";
    return 2;
  }
  const std::vector<int> vehicles = ids_matching(header, std::regex("v(\\d+)_x_m"));
  const std::vector<int> followers = ids_matching(header, std::regex("f(\\d+)_err_m"));
  const nlohmann::json summary = read_summary(d / "summary.json");
  const double min_sep = criterion_limit(summary, "min_separation_m", 1.0);
  const bool link = fs::exists(d / "link.csv");
  const nlohmann::json::json_pointer enabled("/metrics/avoidance/enabled");
  const bool avoidance = summary.contains(enabled) && summary.at(enabled).is_boolean() && summary.at(enabled).get<bool>();
  const int pa = static_cast<int>(number_at(summary, "/metrics/min_separation_pair/0", -1));
  const int pb = static_cast<int>(number_at(summary, "/metrics/min_separation_pair/1", -1));
  const bool has_pair = pa >= 0 && pb >= 0;
  const fs::path other = with.empty() ? fs::path() : fs::path(with) / "timeseries.csv";
  if (!with.empty() && !fs::exists(other)) {
    std::cerr << "error: " << other.string() << ": no run to compare with\n";
    return 2;
  }

  std::ostringstream gp;
  gp << "set datafile separator ','\nset datafile columnheaders\nset datafile missing ''\n"
     << "set terminal pngcairo size 1000,700 font ',10'\nset grid\nset key outside right\n"
     << "data = '" << csv.string() << "'\n";
  // One curve per vehicle; each column spec is a gnuplot expression in which '@' stands
  // for the vehicle's column prefix (v<ID>).
  auto per_vehicle = [&](std::initializer_list<std::string> cols, const std::string& style = "lines lw 1.5") {
    std::ostringstream p;
    for (size_t i = 0; i < vehicles.size(); ++i) {
      const std::string v = "v" + std::to_string(vehicles[i]);
      p << (i ? ", " : "") << "data using ";
      size_t c = 0;
      for (std::string col : cols) {
        for (size_t at; (at = col.find('@')) != std::string::npos;) col.replace(at, 1, v);
        p << (c++ ? ":" : "") << "(" << col << ")";
      }
      p << " with " << style << " title '" << (i == 0 ? "leader " : "") << vehicles[i] << "'";
    }
    return p.str();
  };
  auto vehicle_plot = [&](const std::string& y, const std::string& scale = "") {
    return per_vehicle({"column('t_s')", "column('@" + y + "')" + scale});
  };
  std::vector<Figure> figs;
  // Top view: where the formation flew.
  gp << "set output '" << (d / "topview.png").string() << "'\nset title 'Top view'\n"
     << "set xlabel 'x_W (m, east)'\nset ylabel 'y_W (m, north)'\nset size ratio -1\nplot "
     << per_vehicle({"column('@_x_m')", "column('@_y_m')"}) << "\nset size noratio\n";
  figs.push_back({"topview.png", "Top view of every vehicle's trajectory"});
  // 3-D.
  gp << "set output '" << (d / "trajectory3d.png").string() << "'\nset title 'Trajectories in 3-D'\n"
     << "set xlabel 'x (m)'\nset ylabel 'y (m)'\nset zlabel 'z (m)'\nset view 60,30\nsplot "
     << per_vehicle({"column('@_x_m')", "column('@_y_m')", "column('@_z_m')"}, "lines") << "\n";
  figs.push_back({"trajectory3d.png", "Trajectories in 3-D"});
  // Altitude.
  gp << "set output '" << (d / "altitude.png").string() << "'\nset title 'Altitude'\n"
     << "set xlabel 't (s)'\nset ylabel 'z (m)'\nplot " << vehicle_plot("_z_m")
     << ", data using 't_s':'alt_ref_m' with lines dt 2 lc rgb 'black' title 'reference'\n";
  figs.push_back({"altitude.png", "Altitude of every vehicle and the leader's reference"});
  // Formation error.
  gp << "set output '" << (d / "formation_error.png").string() << "'\nset title 'Formation error (from states)'\n"
     << "set ylabel '|e_i| (m)'\nset logscale y\nset format y '%g'\nplot ";
  for (size_t i = 0; i < followers.size(); ++i)
    gp << (i ? ", " : "") << "data using 't_s':(column('f" << followers[i]
       << "_err_m') > 1e-6 ? column('f" << followers[i] << "_err_m') : 1e-6) with lines title 'follower "
       << followers[i] << "'";
  gp << "\nunset logscale y\nset format y '% h'\n";
  figs.push_back({"formation_error.png", "Formation error of each follower (log scale)"});
  // Separation.
  gp << "set output '" << (d / "separation.png").string() << "'\nset title 'Minimum pairwise separation'\n"
     << "set ylabel 'distance (m)'\nset yrange [0:*]\nplot data using 't_s':'min_sep_m' with lines lw 1.5 title 'min separation', "
     << min_sep << " with lines dt 2 lc rgb 'red' title 'limit " << min_sep << " m'\nset yrange [*:*]\n";
  figs.push_back({"separation.png", "Minimum separation between any two vehicles"});
  // Attitude.
  gp << "set output '" << (d / "attitude.png").string() << "'\nset multiplot layout 2,1 title 'Attitude'\n"
     << "set title 'roll'\nset ylabel 'deg'\nplot " << vehicle_plot("_roll_rad", "*180/pi")
     << "\nset title 'pitch'\nplot " << vehicle_plot("_pitch_rad", "*180/pi") << "\nunset multiplot\n";
  figs.push_back({"attitude.png", "Roll and pitch of every vehicle"});
  if (link) {
    gp << "set output '" << (d / "link.png").string() << "'\nset title 'Age of each vehicle''s latest sample at the monitor'\n"
       << "set ylabel 'age (s, wall clock)'\nset logscale y\nplot ";
    for (size_t i = 0; i < vehicles.size(); ++i)
      gp << (i ? ", " : "") << "'" << (d / "link.csv").string() << "' using 't_s':'v" << vehicles[i]
         << "_age_s' with lines title '" << vehicles[i] << "'";
    gp << "\nunset logscale y\n";
    figs.push_back({"link.png", "Age of each vehicle's latest state sample at the monitor"});
  }
  if (has_pair) {
    // The closest pair: their distance against the safe radius, and (avoidance runs) the
    // geometry of the encounter while within the caution radius.
    const std::string A = "v" + std::to_string(pa), B = "v" + std::to_string(pb);
    const double safe = avoidance ? number_at(summary, "/metrics/avoidance/safe_radius_m", min_sep) : min_sep;
    const double caution = number_at(summary, "/metrics/avoidance/caution_radius_m", 3.0);
    gp << "rho(x) = sqrt((column('" << B << "_x_m') - column('" << A << "_x_m'))**2 + (column('" << B
       << "_y_m') - column('" << A << "_y_m'))**2)\n";
    gp << "set output '" << (d / "pair.png").string() << "'\nset title 'Closest pair: vehicles " << pa << " and " << pb
       << "'\nset xlabel 't (s)'\nset ylabel 'distance (m)'\nset yrange [0:*]\nplot data using 't_s':(rho(0)) with lines lw 1.5 title 'this run'";
    if (!with.empty()) gp << ", '" << other.string() << "' using 't_s':(rho(0)) with lines dt 3 title '" << with << "'";
    gp << ", " << safe << " with lines dt 2 lc rgb 'red' title 'safe radius'\nset yrange [*:*]\n";
    figs.push_back({"pair.png", "Distance between the closest pair over time, with the safe radius"});
    if (avoidance) {
      // lambda: angle from the LOS (A to B) to A's velocity relative to B; beta: cone half-angle.
      gp << "lam(x) = (rx = column('" << B << "_x_m') - column('" << A << "_x_m'), ry = column('" << B << "_y_m') - column('"
         << A << "_y_m'), Vx = column('" << A << "_vx_mps') - column('" << B << "_vx_mps'), Vy = column('" << A
         << "_vy_mps') - column('" << B << "_vy_mps'), atan2(rx*Vy - ry*Vx, rx*Vx + ry*Vy) * 180/pi)\n";
      gp << "set output '" << (d / "angles.png").string() << "'\nset title 'Encounter geometry of vehicles " << pa << " and "
         << pb << " within the caution radius (" << caution << " m)'\nset ylabel 'angle (deg)'\nplot data using 't_s':(rho(0) <= "
         << caution << " ? lam(0) : NaN) with lines lw 1.5 title 'lambda (LOS to relative velocity)', data using 't_s':(rho(0) <= "
         << caution << " ? asin(" << safe << "/rho(0) < 1 ? " << safe << "/rho(0) : 1)*180/pi : NaN) with lines dt 2 title '+beta (cone)', "
         << "data using 't_s':(rho(0) <= " << caution << " ? -asin(" << safe << "/rho(0) < 1 ? " << safe
         << "/rho(0) : 1)*180/pi : NaN) with lines dt 2 title '-beta'\n";
      figs.push_back({"angles.png", "LOS-to-relative-velocity angle against the collision cone, within the caution radius"});
    }
    // The pair seen from the leader (positions minus the leader's): the swap paths and the
    // dodge, in this run and (--with) the other.
    const std::string L = "v" + std::to_string(vehicles.front());
    gp << "set output '" << (d / "pair_paths.png").string() << "'\nset title 'Vehicles " << pa << " and " << pb
       << " relative to the leader" << (with.empty() ? std::string() : ": this run (solid), " + with + " (dashed)")
       << "' noenhanced\nset xlabel 'x - x(leader) (m)'\nset ylabel 'y - y(leader) (m)'\nset xtics 0.5\nset size ratio -1\nplot ";
    for (const std::string& v : {A, B}) {
      auto rel = [&](const std::string& src) {
        return src + " using (column('" + v + "_x_m') - column('" + L + "_x_m')):(column('" + v + "_y_m') - column('" + L +
               "_y_m'))";
      };
      gp << (v == A ? "" : ", ") << rel("data") << " with lines lw 1.5 title '" << v << "'";
      if (!with.empty()) gp << ", " << rel("'" + other.string() + "'") << " with lines dt 3 title '" << v << " (other)'";
    }
    gp << "\nset size noratio\nset xtics autofreq\n";
    figs.push_back({"pair_paths.png", "The closest pair's paths relative to the leader"});
  }
  const fs::path script = d / "plots.gp";
  std::ofstream(script) << gp.str();
  const std::string cmd = "gnuplot '" + script.string() + "' 2> '" + (d / "plots.log").string() + "'";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    std::cerr << "error: gnuplot failed (" << (d / "plots.log").string() << "):\n" << slurp(d / "plots.log");
    return 3;
  }
  std::ofstream html(d / "index.html");
  html << "<!doctype html><html><head><meta charset='utf-8'><title>skein run " << html_escape(d.filename().string())
       << "</title><style>body{font-family:sans-serif;margin:2em}img{max-width:48%;margin:1%}"
          "pre{background:#f4f4f4;padding:1em;float:right;width:40%;overflow:auto}</style></head><body>"
       << "<h1>skein run: " << html_escape(d.string()) << "</h1><pre>" << html_escape(slurp(d / "summary.txt"))
       << "\n" << html_escape(summary.dump(2)) << "</pre>";
  for (const auto& f : figs) html << "<figure><img src='" << f.file << "' alt='" << f.title << "'><figcaption>" << f.title << "</figcaption></figure>";
  html << "</body></html>\n";
  if (!quiet) std::cout << "figures: " << (d / "index.html").string() << "\n";
  return 0;
}

}  // namespace skein::cli
