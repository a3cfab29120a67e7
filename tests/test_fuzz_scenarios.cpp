// The scenario fuzz: seeded mutants of every shipped scenario (a numeric leaf set to NaN,
// inf, +-1e308, 0, -1, tiny or scaled; a key deleted, duplicated, quoted, unknown, turned
// into a list or a mapping; the file cut short, spliced with noise or given a second
// document) each either refused with file:line:col and the key, or flown to the end with
// every state finite and a summary that is valid JSON, whose PASS has every criterion
// measured. Never an exception of another kind, a crash or a hang (the ctest timeout).
// In batches (gtest sharding spreads them over ctest's parallel runs); SKEIN_FUZZ_MUTANTS
// sets the total (default 2400), SKEIN_FUZZ_SEED the seed (default 1).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "skein/config/loader.hpp"
#include "skein/plant/random.hpp"
#include "skein/sim/sim.hpp"

using namespace skein;

namespace {

constexpr int kBatches = 48;

long env_or(const char* name, long fallback) {
  const char* e = std::getenv(name);
  return e ? std::strtol(e, nullptr, 10) : fallback;
}

struct Shipped {
  std::string name, text;
};

const std::vector<Shipped>& shipped() {
  static const std::vector<Shipped> all = [] {
    std::vector<Shipped> v;
    for (const auto& e : std::filesystem::recursive_directory_iterator(std::string(SKEIN_SOURCE_DIR) + "/scenarios"))
      if (e.path().extension() == ".yaml") {
        std::ifstream in(e.path());
        std::stringstream ss;
        ss << in.rdbuf();
        v.push_back({e.path().filename().string(), ss.str()});
      }
    std::sort(v.begin(), v.end(), [](const Shipped& a, const Shipped& b) { return a.name < b.name; });
    return v;
  }();
  return all;
}

/// Every scalar of the tree (a pointer to be replaced in place), depth first.
void scalars(YAML::Node n, std::vector<YAML::Node>* out) {
  if (n.IsScalar()) {
    out->push_back(n);
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) scalars(n[i], out);
  } else if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it) scalars(it->second, out);
  }
}

void maps(YAML::Node n, std::vector<YAML::Node>* out) {
  if (n.IsMap()) {
    out->push_back(n);
    for (auto it = n.begin(); it != n.end(); ++it) maps(it->second, out);
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) maps(n[i], out);
  }
}

std::string emit(const YAML::Node& n) {
  YAML::Emitter e;
  e << n;
  return std::string(e.c_str()) + "\n";
}

/// One mutant of `text` (what was done, the new text).
std::pair<std::string, std::string> mutate(const std::string& text, plant::Rng& g) {
  auto pick = [&](std::size_t n) { return static_cast<std::size_t>(g.next_u64() % n); };
  const int kind = static_cast<int>(pick(100));
  if (kind < 60) {  // a leaf's value
    YAML::Node root = YAML::Load(text);
    std::vector<YAML::Node> leaves;
    scalars(root, &leaves);
    static const char* const values[] = {".nan", ".inf", "-.inf", "1e308", "-1e308", "0", "-1", "1e-9", "1e9",
                                         "\"70\"", "2.5", "-0.5", "true", "x"};
    YAML::Node leaf = leaves[pick(leaves.size())];
    std::string v = values[pick(sizeof values / sizeof *values)];
    if (v == "2.5" || v == "-0.5") {  // scaled by a power of ten
      char b[64];
      const double x = std::strtod(leaf.Scalar().c_str(), nullptr);
      std::snprintf(b, sizeof b, "%.6g", x * std::pow(10.0, static_cast<double>(pick(13)) - 6.0) * std::atof(v.c_str()));
      v = b;
    }
    const std::string was = leaf.Scalar();
    leaf = YAML::Load(v);
    return {"leaf '" + was + "' -> " + v, emit(root)};
  }
  if (kind < 85) {  // a key
    YAML::Node root = YAML::Load(text);
    std::vector<YAML::Node> ms;
    maps(root, &ms);
    YAML::Node m = ms[pick(ms.size())];
    std::vector<std::string> keys;
    for (auto it = m.begin(); it != m.end(); ++it) keys.push_back(it->first.Scalar());
    if (keys.empty()) return {"none", text};
    const std::string k = keys[pick(keys.size())];
    switch (pick(4)) {
      case 0: m.remove(k); return {"deleted " + k, emit(root)};
      case 1: m["unknown_" + k] = 1; return {"unknown key beside " + k, emit(root)};
      case 2: m[k] = YAML::Load("[1, 2]"); return {k + " -> a list", emit(root)};
      default: m[k] = YAML::Load("{a: 1}"); return {k + " -> a mapping", emit(root)};
    }
  }
  // The text itself.
  std::string t = text;
  switch (pick(5)) {
    case 0: return {"cut short", t.substr(0, pick(t.size()))};
    case 1: {
      const std::size_t at = pick(t.size());
      std::string noise;
      for (int i = 0; i < 8; ++i) noise += static_cast<char>(32 + pick(95));
      return {"noise", t.insert(at, noise)};
    }
    case 2: return {"second document", t + "---\nname: again\n"};
    case 3: {  // a line written twice: a duplicate key
      std::vector<std::string> lines;
      std::stringstream ss(t);
      for (std::string l; std::getline(ss, l);) lines.push_back(l);
      const std::size_t i = pick(lines.size());
      lines.insert(lines.begin() + static_cast<long>(i), lines[i]);
      std::string out;
      for (const auto& l : lines) out += l + "\n";
      return {"line " + std::to_string(i + 1) + " twice", out};
    }
    default: return {"empty", ""};
  }
}

class Fuzz : public ::testing::TestWithParam<int> {};

TEST_P(Fuzz, EveryMutantIsRefusedWithItsPlaceOrFliesFinite) {
  const long total = env_or("SKEIN_FUZZ_MUTANTS", 2400);
  const long seed = env_or("SKEIN_FUZZ_SEED", 1);
  const std::regex placed(R"(^[^:]+\.yaml(:\d+:\d+)?: .+)");
  int refused = 0, flown = 0;
  for (long i = GetParam(); i < total; i += kBatches) {
    plant::Rng g(plant::stream_seed(static_cast<std::uint64_t>(seed), static_cast<int>(i), 7));
    const Shipped& base = shipped()[static_cast<std::size_t>(g.next_u64() % shipped().size())];
    std::pair<std::string, std::string> m;
    try {
      m = mutate(base.text, g);
    } catch (const YAML::Exception&) {
      continue;  // the mutation itself could not be formed
    }
    const std::string what = "mutant " + std::to_string(i) + " of " + base.name + " (" + m.first + ")";
    std::optional<skein::Scenario> sc;
    try {
      sc = config::parse_scenario(m.second, base.name);
    } catch (const config::ScenarioError& e) {
      ++refused;
      // One error a line (every independent one the file has): each placed.
      const std::string all = e.what();
      for (std::size_t a = 0, b = 0; a <= all.size(); a = b + 8) {
        b = std::min(all.find("\nerror: ", a), all.size());
        EXPECT_TRUE(std::regex_match(all.substr(a, b - a), placed)) << what << ": " << all;
      }
      continue;
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": parse threw " << e.what();
      continue;
    }
    ++flown;
    try {
      const monitor::Summary s = sim::run(*sc, nullptr);
      const nlohmann::json j = nlohmann::json::parse(s.to_json().dump());
      EXPECT_TRUE(j.is_object()) << what;
      if (s.pass) {
        for (const auto& c : s.criteria) EXPECT_TRUE(std::isfinite(c.value)) << what << ": PASS without " << c.name;
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": validated, then the flight failed: " << e.what() << "\n" << m.second;
    }
  }
  RecordProperty("refused", refused);
  RecordProperty("flown", flown);
  std::printf("batch %d: %d refused, %d flown\n", GetParam(), refused, flown);
}

INSTANTIATE_TEST_SUITE_P(Batches, Fuzz, ::testing::Range(0, kBatches));

}  // namespace
