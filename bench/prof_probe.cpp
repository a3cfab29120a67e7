#include <chrono>
#include <cstdio>
#include "skein/agent/bus.hpp"
#include "skein/agent/vehicle.hpp"
#include "skein/config/loader.hpp"
using namespace skein;
extern unsigned long long g_prof[10];
int main() {
  const agent::Scenario sc = config::load_scenario(std::string(SKEIN_SOURCE_DIR) + "/scenarios/square_turns.yaml");
  auto cache = std::make_shared<const agent::ControllerCache>(sc);
  std::vector<agent::Vehicle> v;
  for (const auto& s : sc.vehicles) v.emplace_back(sc, s.id, cache);
  agent::InMemoryBus bus;
  std::int64_t k = 0;
  for (; k < 1200; ++k) {
    for (auto& x : v) { bus.publish(x.control(k, bus.inbox_for(x.id()))); for (const auto& r : x.references()) bus.publish(r); }
    bus.commit();
    for (auto& x : v) x.advance();
  }
  const agent::Inbox in = bus.inbox_for(v[0].id());
  for (int rep = 0; rep < 5; ++rep) {
    for (auto& g : g_prof) g = 0;
    auto t0 = std::chrono::steady_clock::now();
    const int n = 20000;
    for (int i = 0; i < n; ++i) { auto& m = v[0].control(k, in); asm volatile("" :: "r"(&m)); }
    auto t1 = std::chrono::steady_clock::now();
    std::printf("%.0f ns | fill %llu moves %llu predict %llu lqt %llu zcopy+tangents %llu refs %llu aug/rs %llu ycopy %llu (TSC)\n",
      std::chrono::duration<double, std::nano>(t1 - t0).count() / n, g_prof[0]/n, g_prof[1]/n, g_prof[2]/n, g_prof[3]/n, g_prof[5]/n, g_prof[6]/n, g_prof[7]/n, g_prof[8]/n);
  }
}
