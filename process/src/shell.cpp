#include "skein/process/shell.hpp"

#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <vector>

#include "skein/process/suggest.hpp"
#include "skein/process/process.hpp"

namespace skein::process {

namespace {


/// A value outside a fixed set (CLI11's "--mode: reltime not in {lockstep,realtime}"): the
/// closest member as " (did you mean X?)", else "".
std::string member_suggestion(const std::string& message) {
  const auto in = message.rfind(" not in {");
  const auto colon = message.rfind(": ", in);
  if (in == std::string::npos || colon == std::string::npos || message.back() != '}') return "";
  const std::string word = message.substr(colon + 2, in - colon - 2);
  std::vector<std::string> names;
  const std::string list = message.substr(in + 9, message.size() - in - 10);
  for (std::size_t a = 0, b; a <= list.size(); a = b + 1) {
    b = list.find(',', a);
    if (b == std::string::npos) b = list.size();
    names.push_back(list.substr(a, b - a));
  }
  return suggestion(word, names);
}

/// Every option name of app and of its parent chain ("--out", "-q").
std::vector<std::string> option_names(const CLI::App* app) {
  std::vector<std::string> names;
  for (; app; app = app->get_parent())
    for (const CLI::Option* o : app->get_options()) {
      for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
      for (const std::string& s : o->get_snames()) names.push_back("-" + s);
    }
  return names;
}

/// Names an unknown subcommand or option; "" when every token is known.
std::string unknown_token(CLI::App& app, int argc, char** argv) {
  CLI::App* at = &app;
  const std::vector<CLI::App*> subs = app.get_subcommands([](CLI::App*) { return true; });
  for (int i = 1; i < argc; ++i) {
    const std::string t = argv[i];
    if (t == "--") break;
    const bool option = t.size() > 1 && t[0] == '-' && std::isalpha(static_cast<unsigned char>(t[t[1] == '-' ? 2 : 1]));
    if (option) {
      const std::string name = t.substr(0, t.find('='));
      const std::vector<std::string> names = option_names(at);
      if (std::find(names.begin(), names.end(), name) == names.end())
        return "unknown option '" + name + "'" + suggestion(name, names) + "; see --help";
    } else if (at == &app && !subs.empty() && (i == 1 || argv[i - 1][0] != '-')) {
      // The first word names the subcommand.
      std::vector<std::string> names;
      for (CLI::App* s : subs) names.push_back(s->get_name());
      const auto it = std::find(names.begin(), names.end(), t);
      if (it == names.end()) return "unknown command '" + t + "'" + suggestion(t, names) + "; see --help";
      at = subs[static_cast<std::size_t>(it - names.begin())];
    }
  }
  return "";
}

}  // namespace

std::string version() {
  return std::string("skein ") + SKEIN_VERSION + " (git " + SKEIN_GIT_REVISION + ")";
}

nlohmann::json provenance(const std::string& program, int argc, char** argv) {
  std::string command;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    const bool plain = !a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"
                                                         "_-./=,:@+") == std::string::npos;
    if (!plain) {
      std::string q = "'";
      for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      a = q + "'";
    }
    command += (i ? " " : "") + a;
  }
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  char when[32] = "";
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return {{"program", program},     {"version", version()}, {"command", command},
          {"host", std::string(host)}, {"start_utc", when},    {"pid", static_cast<long long>(getpid())}};
}

CLI::Validator finite_in(double lo, double hi, bool lo_open) {
  char desc[96];
  std::snprintf(desc, sizeof desc, "%s%g, %g]", lo_open ? "(" : "[", lo, hi);
  return CLI::Validator(
      [=](std::string& v) -> std::string {
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0' || !std::isfinite(x)) return "expected a finite number, got '" + v + "'";
        if (lo_open ? !(x > lo) : !(x >= lo)) return "'" + v + "' is outside " + desc;
        if (!(x <= hi)) return "'" + v + "' is outside " + desc;
        return "";
      },
      std::string("NUMBER in ") + desc);
}

std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  if (!app.get_option_no_throw("--version")) app.set_version_flag("--version", version());
  if (const std::string bad = unknown_token(app, argc, argv); !bad.empty()) {
    std::fprintf(stderr, "error: %s\n", bad.c_str());
    return kExitBadInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);  // prints the help, 0
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: %s%s; see --help\n", e.what(), member_suggestion(e.what()).c_str());
    return kExitBadInput;
  }
  return std::nullopt;
}

int run_guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    log("error: %s", e.what());
    return kExitError;
  }
}

}  // namespace skein::process
