// Google Benchmark: the numbers in docs/performance.md.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

#include <benchmark/benchmark.h>

#include "skein/link/bus.hpp"
#include "skein/vehicle/vehicle.hpp"
#include "skein/config/loader.hpp"
#include "skein/link/blackbox.hpp"
#include "skein/sim/sim.hpp"
#include "skein/dds/cdr.hpp"
#include "skein/link/mcap.hpp"
#include "skein/monitor/flight_mcap.hpp"
#include "skein_idl_text.hpp"

using namespace skein;

namespace {
skein::Scenario load(const char* name) {
  return config::load_scenario(std::string(SKEIN_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
}
}  // namespace

static void BM_PlantRk4Step(benchmark::State& st) {
  const plant::QuadrotorParams p;
  plant::QuadrotorState s = plant::QuadrotorState::hover(p, {0, 0, 10});
  const Eigen::Vector4d cmd = Eigen::Vector4d::Constant(p.hover_rotor_speed_radps() * 1.001);
  for (auto _ : st) {
    s = plant::step(s, cmd, p, {}, 1e-3);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_PlantRk4Step);

static void BM_MpcFirstMove(benchmark::State& st) {
  const skein::Scenario sc = load("square_turns");
  const skein::FormationController cache(sc);
  const Eigen::VectorXd xa = Eigen::VectorXd::Random(cache.horizontal().augmented_states());
  const Eigen::VectorXd rs = Eigen::VectorXd::Random(2 * sc.controller.horizon_steps);
  for (auto _ : st) benchmark::DoNotOptimize(cache.horizontal().first_move(xa, rs));
}
BENCHMARK(BM_MpcFirstMove);

// The leader's horizontal MPC, both axes: the whole move sequences (Arg bit 0) and the
// prediction (bit 1).
static void BM_MpcMovesAndPrediction(benchmark::State& st) {
  const skein::Scenario sc = load("square_turns");
  const skein::FormationController cache(sc);
  const skein::IncrementalMpc& mpc = cache.horizontal();
  const Eigen::MatrixXd X = Eigen::MatrixXd::Random(mpc.augmented_states(), 2);
  const Eigen::VectorXd x[2] = {X.col(0), X.col(1)};
  const Eigen::VectorXd rs[2] = {Eigen::VectorXd::Random(2 * sc.controller.horizon_steps),
                                 Eigen::VectorXd::Random(2 * sc.controller.horizon_steps)};
  Eigen::VectorXd du;
  Eigen::MatrixXd dU(sc.controller.control_moves, 2), Y;
  for (int a = 0; a < 2; ++a) {
    mpc.moves(x[a], rs[a], &du);
    dU.col(a) = du;
  }
  for (auto _ : st) {
    if (st.range(0) & 1)
      for (int a = 0; a < 2; ++a) {
        mpc.moves(x[a], rs[a], &du);
        dU.col(a) = du;
      }
    if (st.range(0) & 2) mpc.predict(X, dU, &Y);
    benchmark::DoNotOptimize(Y.data());
    benchmark::DoNotOptimize(dU.data());
  }
  st.SetLabel(st.range(0) == 1 ? "moves" : st.range(0) == 2 ? "prediction" : "both");
}
BENCHMARK(BM_MpcMovesAndPrediction)->Arg(1)->Arg(2)->Arg(3);

// The vertical LQT over its preview, without (follower) and with (leader) the prediction.
static void BM_Lqt(benchmark::State& st) {
  const skein::Scenario sc = load("square_turns");
  const skein::FormationController cache(sc);
  const Eigen::VectorXd x = Eigen::Vector2d(9.8, 0.1);
  Eigen::MatrixXd refs(2, sc.controller.horizon_steps), pred;
  refs.row(0).setConstant(10.0);
  refs.row(1).setZero();
  skein::Lqt::Workspace ws;
  for (auto _ : st) benchmark::DoNotOptimize(cache.vertical().control(x, refs, &ws, st.range(0) ? &pred : nullptr));
  st.SetLabel(st.range(0) ? "with prediction" : "first input only");
}
BENCHMARK(BM_Lqt)->Arg(0)->Arg(1);

// One control tick of a vehicle (outer loops, no plant integration), fed from a bus that
// holds a real mid-flight state.
static void BM_ControlTick(benchmark::State& st) {
  const skein::Scenario sc = load("square_turns");
  auto cache = std::make_shared<const skein::FormationController>(sc);
  std::vector<skein::Vehicle> v;
  for (const auto& s : sc.vehicles) v.emplace_back(sc, s.id, cache);
  skein::InMemoryBus bus;
  std::int64_t k = 0;
  for (; k < 1200; ++k) {  // fly into the first turn
    for (auto& x : v) {
      bus.publish(x.control(k, bus.inbox_for(x.id())));
      for (const auto& r : x.references()) bus.publish(r);
    }
    bus.commit();
    for (auto& x : v) x.advance();
  }
  skein::Vehicle& who = v[static_cast<size_t>(st.range(0))];
  const skein::Inbox in = bus.inbox_for(who.id());
  for (auto _ : st) benchmark::DoNotOptimize(who.control(k, in));
  st.SetLabel(st.range(0) == 0 ? "leader (with 3 references)" : "follower");
}
BENCHMARK(BM_ControlTick)->Arg(0)->Arg(1);

// A follower's tick with 8 neighbours in the middle of a swap: eight followers on a circle
// of radius 4 m crossing to the antipodes, stopped at the first step at which follower 1's
// safety filter changes its command (arg 1) or with the filter off (arg 0).
static void BM_ControlTickEightNeighbours(benchmark::State& st) {
  std::string y = "name: bench8\nduration_s: 40\nvehicles:\n  - {id: 0, role: leader, position_m: [0, 0, 10]}\n";
  std::string a, b;
  for (int i = 0; i < 8; ++i) {
    const double th = 2 * M_PI * i / 8, x = -8 + 4 * std::cos(th), yy = 4 * std::sin(th);
    y += "  - {id: " + std::to_string(i + 1) + ", role: follower}\n";
    a += (i ? ", " : "") + std::to_string(i + 1) + ": [" + std::to_string(x) + ", " + std::to_string(yy) + ", 0]";
    b += (i ? ", " : "") + std::to_string(i + 1) + ": [" + std::to_string(-16 - x) + ", " + std::to_string(-yy) + ", 0]";
  }
  y += "formation:\n  initial: a\n  patterns:\n    a: {" + a + "}\n    b: {" + b + "}\n  changes:\n    - {t_s: 4, pattern: b, transition_s: 6}\n";
  y += "path:\n  waypoints_m: [[0, 0], [200, 0]]\n  cruise_speed_mps: 1.5\n  start_s: 1\navoidance: {enabled: true}\n";
  y += std::string("safety: {enabled: ") + (st.range(0) ? "true" : "false") + "}\n";
  const skein::Scenario sc = config::parse_scenario(y, "bench8.yaml");
  auto cache = std::make_shared<const skein::FormationController>(sc);
  std::vector<skein::Vehicle> v;
  for (const auto& s : sc.vehicles) v.emplace_back(sc, s.id, cache);
  skein::InMemoryBus bus;
  std::int64_t k = 0;
  bool active = false;
  for (; k < 1000 && !active; ++k) {
    for (auto& x : v) {
      const skein::VehicleStateMsg& m = x.control(k, bus.inbox_for(x.id()));
      if (x.id() == 1 && m.safety == skein::SafetyState::Active) active = true;
      bus.publish(m);
      for (const auto& r : x.references()) bus.publish(r);
    }
    bus.commit();
    for (auto& x : v) x.advance();
  }
  if (!active) k = 400;  // filter off: the same stretch of the swap
  skein::Vehicle& who = v[1];
  const skein::Inbox in = bus.inbox_for(who.id());
  for (auto _ : st) benchmark::DoNotOptimize(who.control(k, in));
  st.SetLabel(st.range(0) ? "follower, 8 neighbours, safety filter changing the command" : "follower, 8 neighbours, filter off");
}
BENCHMARK(BM_ControlTickEightNeighbours)->Arg(0)->Arg(1);

// One control period of plant integration with the inner loop (20 RK4 steps at 1 kHz).
static void BM_PlantPeriod(benchmark::State& st) {
  const skein::Scenario sc = load("square_turns");
  skein::Vehicle v(sc, 1);
  skein::InMemoryBus bus;
  v.control(0, bus.inbox_for(1));
  for (auto _ : st) v.advance();
}
BENCHMARK(BM_PlantPeriod);

// One step into a vehicle's black box: the record formed and handed to the kernel
// (write(2) into the page cache of a file in /tmp), as skein-agent does every step.
static void BM_BlackBoxStep(benchmark::State& st) {
  const skein::Scenario sc = load("square_turns");
  skein::Vehicle v(sc, 1);
  skein::InMemoryBus bus;
  skein::VehicleStateMsg m = v.control(0, bus.inbox_for(1));
  const std::string path = "/tmp/skein_bench_blackbox_" + std::to_string(getpid()) + ".csv";
  {
    skein::BlackBox box(path, false);
    for (auto _ : st) {
      ++m.step;
      benchmark::DoNotOptimize(box.write(m, skein::StepInputs{0.02, 0.02, 3, m.step}));
    }
  }
  std::remove(path.c_str());
}
BENCHMARK(BM_BlackBoxStep);

// flight.mcap, one control step of square_turns (4 vehicles) as skein sim records it: each
// state serialized (Cyclone's serializer) and written, and the scene of the row on the
// steps it is due (10 Hz of a 50 Hz control: every fifth); references at 2 Hz are left out
// (their cost is a memcpy of 5 kB per follower every 25 steps). Into a file in /tmp.
static void BM_McapStep(benchmark::State& st) {
  const skein::Scenario sc = load("square_turns");
  std::vector<skein::VehicleStateMsg> states;
  skein::InMemoryBus bus;
  for (const auto& v : sc.vehicles) {
    skein::Vehicle vehicle(sc, v.id);
    states.push_back(vehicle.control(0, bus.inbox_for(v.id)));
  }
  const std::string path = "/tmp/skein_bench_" + std::to_string(getpid()) + ".mcap";
  {
    mcap::Writer w(path, "skein");
    monitor::FlightMcap flight(&w, sc, skein::idl::kText);
    dds::CdrEncoder enc;
    monitor::RowSummary rs;
    rs.pair[0] = 0;
    rs.pair[1] = 1;
    rs.min_separation_m = 4.0;
    const std::map<int, monitor::FollowerCells> judged = {{1, {}}, {2, {}}, {3, {}}};
    std::int64_t k = 0;
    std::size_t bytes = 0;
    for (auto _ : st) {
      for (auto& s : states) {
        s.step = k;
        const std::string cdr = enc.state(s, dds::WireStamp{sc.hash, k});
        bytes += cdr.size();
        flight.state(s.vehicle_id, k, monitor::FlightMcap::kNoPublishTime, cdr);
      }
      if (st.range(0)) flight.row(k, states, rs, judged);
      ++k;
    }
    st.counters["state_bytes_per_step"] = static_cast<double>(bytes) / static_cast<double>(st.iterations());
    w.close();
  }
  std::remove(path.c_str());
}
BENCHMARK(BM_McapStep)->Arg(0)->Arg(1);  // 0: states only; 1: and the scene

static void BM_ComprehensiveManeuver(benchmark::State& st) {
  const skein::Scenario sc = load("comprehensive");
  for (auto _ : st) benchmark::DoNotOptimize(sim::run(sc, nullptr));
  st.counters["realtime_factor"] = benchmark::Counter(
      sc.duration_s * static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ComprehensiveManeuver)->Unit(benchmark::kMillisecond)->Iterations(3);

BENCHMARK_MAIN();
