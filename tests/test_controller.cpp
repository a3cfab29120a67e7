// The vehicle split: a follower takes the lead mid-flight with no re-construction; a
// controller step restored from a snapshot repeats itself exactly; the control ticks of
// both roles (with collision avoidance and the safety filter active) allocate nothing; the LQT reads strided
// previews correctly and rejects wrong sizes; a Riccati iteration that cannot converge
// throws.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <map>
#include <vector>

#include "skein/link/bus.hpp"
#include "skein/vehicle/vehicle.hpp"
#include "skein/config/loader.hpp"

using namespace skein;

// ---- a counting allocator for this test binary -------------------------------------------
// malloc itself is interposed (glibc's own entry points do the work), so every heap
// allocation is seen: operator new, std containers, and Eigen's aligned_malloc, which calls
// malloc directly. (Eigen's EIGEN_RUNTIME_NO_MALLOC check is set too; it asserts only in
// builds without NDEBUG.)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
}
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace
extern "C" void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) {
  count();
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}

namespace {
/// Heap allocations made by f().
template <class F>
long allocations_in(F&& f) {
  g_allocations = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  f();
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  return g_allocations;
}
}  // namespace

namespace {

skein::Scenario load(const std::string& name) {
  return config::load_scenario(std::string(SKEIN_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
}

/// One process's worth of vehicles on the in-memory bus, stepped as `skein sim` does.
struct Swarm {
  explicit Swarm(const skein::Scenario& s) : sc(s), controller(std::make_shared<const skein::FormationController>(s)) {
    for (const auto& v : s.vehicles) vehicles.emplace(v.id, std::make_unique<skein::Vehicle>(s, v.id, controller));
  }
  void step() {
    for (auto& [id, v] : vehicles) {
      bus.publish(v->control(k, bus.inbox_for(id)));
      for (const auto& r : v->references()) bus.publish(r);
    }
    bus.commit();
    for (auto& [id, v] : vehicles) v->advance();
    ++k;
  }
  void lose(int id) {
    vehicles.erase(id);
    bus.remove(id);
  }
  const skein::Scenario& sc;
  std::shared_ptr<const skein::FormationController> controller;
  std::map<int, std::unique_ptr<skein::Vehicle>> vehicles;
  skein::InMemoryBus bus;
  std::int64_t k = 0;
};

constexpr double kTakeoverTime_s = 20.0;  // cruising on the straight line
constexpr double kSettle_s = 30.0;
constexpr double kSettledPathError_m = 0.05;
constexpr double kSettledFormationError_m = 0.05;
constexpr double kMinSeparation_m = 1.0;

}  // namespace

TEST(Controller, AFollowerTakesTheLeadMidFlightAndTheFlightContinuesAlongThePath) {
  const skein::Scenario sc = load("square_straight");  // leader 0, followers 1, 2, 3
  Swarm swarm(sc);
  const auto takeover = static_cast<std::int64_t>(kTakeoverTime_s / sc.control_dt_s);
  while (swarm.k < takeover) swarm.step();
  // The leader is lost; follower 1 takes the lead at this step boundary.
  swarm.lose(0);
  skein::Vehicle& heir = *swarm.vehicles.at(1);
  heir.controller_state().role = skein::Role::Leader;
  heir.controller_state().view = skein::Leadership{1, 2};  // a handover by hand takes a higher term
  const skein::PathReference path(sc.path);
  const skein::AltitudeProfile altitude(sc.altitude);
  const skein::FormationSchedule schedule = sc.schedule();
  double min_sep = 1e9;
  const auto end = takeover + static_cast<std::int64_t>(kSettle_s / sc.control_dt_s);
  while (swarm.k < end) {
    const std::int64_t k = swarm.k;
    swarm.step();
    ASSERT_EQ(heir.last_state().role, skein::Role::Leader);
    ASSERT_EQ(heir.references().size(), 2u) << "one reference for each remaining follower";
    for (const auto& r : heir.references()) {
      EXPECT_EQ(r.leader_id, 1);
      EXPECT_EQ(r.issue_step, k);
      EXPECT_NE(r.follower_id, 1);
    }
    for (int f : {2, 3}) {
      EXPECT_EQ(swarm.vehicles.at(f)->last_state().mode, skein::Mode::Tracking)
          << "follower " << f << " at step " << k << ": the new leader's references come without a gap";
      for (int g : {1, 2, 3})
        if (g != f) min_sep = std::min(min_sep, (swarm.vehicles.at(f)->truth().p_W - swarm.vehicles.at(g)->truth().p_W).norm());
    }
  }
  // The new leader flies the path from where the old leader was meant to be ...
  const double t = static_cast<double>(swarm.k - 1) * sc.control_dt_s;
  const Eigen::Vector3d on_path(path.at(t).p_W.x(), path.at(t).p_W.y(), altitude.at(t).z_m);
  const Eigen::Vector3d p1 = heir.truth().p_W;
  EXPECT_LT((p1 - on_path).norm(), kSettledPathError_m) << "new leader at " << p1.transpose() << ", path at "
                                                          << on_path.transpose();
  // ... and the others hold their own slots of the pattern around it; its slot stays empty.
  const Eigen::Vector2d heading = heir.truth().v_W.head<2>().normalized();
  for (int f : {2, 3}) {
    const Eigen::Vector3d slot = skein::formation_point(p1, heading, schedule.offset(f, t));
    EXPECT_LT((swarm.vehicles.at(f)->truth().p_W - slot).norm(), kSettledFormationError_m) << "follower " << f;
  }
  EXPECT_GT(min_sep, kMinSeparation_m) << "the formation moves rigidly with the new leader";
}

TEST(Controller, AFollowerHoldsTheLostLeadersHorizonUntilTheNewLeadersFirstReferenceArrives) {
  // The heir's state (leading, term 2) can arrive a step before its first reference: the
  // follower adopts the new leader and holds on the lost leader's last horizon meanwhile.
  // A reference the superseded leader issues after that is a stale leader's: never flown.
  const skein::Scenario sc = load("square_straight");
  Swarm swarm(sc);
  while (swarm.k < static_cast<std::int64_t>(kTakeoverTime_s / sc.control_dt_s)) swarm.step();
  skein::FormationRefMsg held;
  for (const auto& r : swarm.vehicles.at(0)->references())
    if (r.follower_id == 2) held = r;
  ASSERT_EQ(held.issue_step, swarm.k - 1);
  skein::VehicleStateMsg heir = swarm.vehicles.at(1)->last_state();
  heir.role = skein::Role::Leader;
  heir.term = 2;
  skein::Vehicle& f = *swarm.vehicles.at(2);
  skein::Inbox in;
  in.reference = &held;
  in.states = {&heir};
  EXPECT_EQ(f.control(swarm.k, in).mode, skein::Mode::Tracking);
  EXPECT_EQ(f.controller_state().view.leader, 1);
  EXPECT_EQ(f.controller_state().view.term, 2u);
  f.advance();
  ++heir.step;
  skein::FormationRefMsg stale = held;  // the old leader, still flying in term 1, issues one more
  stale.issue_step = swarm.k;
  in.reference = &stale;
  EXPECT_EQ(f.control(swarm.k + 1, in).mode, skein::Mode::Hover);
}

TEST(Controller, AStepRestoredFromASnapshotRepeatsExactly) {
  const skein::Scenario sc = load("square_turns");
  const skein::FormationController c(sc);
  Swarm swarm(sc);
  while (swarm.k < 500) swarm.step();
  // Step vehicle 2 twice from the same snapshot, once with a fresh workspace.
  skein::Vehicle& v = *swarm.vehicles.at(2);
  const skein::ControllerState before = v.controller_state();
  skein::Estimate own;
  own.x = v.truth();
  const skein::Inbox in = swarm.bus.inbox_for(2);
  skein::ControllerState s1 = before, s2 = before;
  skein::ControllerWorkspace w1(c), w2(c);
  skein::ControllerOutput o1, o2;
  c.step(swarm.k, own, in, &s1, &w1, &o1);
  c.step(swarm.k, own, in, &s2, &w2, &o2);
  EXPECT_EQ(o1.command.attitude.roll_rad, o2.command.attitude.roll_rad);
  EXPECT_EQ(o1.command.attitude.pitch_rad, o2.command.attitude.pitch_rad);
  EXPECT_EQ(o1.command.accel_z_mps2, o2.command.accel_z_mps2);
  EXPECT_EQ(s1.tilt_cmd, s2.tilt_cmd);
  EXPECT_EQ(s1.state_sequence, before.state_sequence + 1);
  EXPECT_NE(s1.xm_prev[0], before.xm_prev[0]) << "the step moved the state on";
}

TEST(Controller, TheAllocationCounterSeesNewContainersAndEigen) {
  // The oracle of the next test can fail: each of these allocates.
  EXPECT_GE(allocations_in([] { std::vector<int> v(3); asm volatile("" : : "r"(v.data()) : "memory"); }), 1);
  Eigen::internal::set_is_malloc_allowed(true);
  g_allocations = 0;
  g_counting = true;
  { Eigen::MatrixXd m = Eigen::MatrixXd::Zero(8, 8); asm volatile("" : : "r"(m.data()) : "memory"); }
  g_counting = false;
  EXPECT_GE(g_allocations, 1);
}

TEST(Controller, ControlTicksOfBothRolesWithAvoidanceAndTheSafetyFilterActiveAllocateNothing) {
  const skein::Scenario sc = load("avoidance/square_swap");  // four through the leader: both layers act
  Swarm swarm(sc);
  auto filtering = [&] {
    for (const auto& [id, v] : swarm.vehicles)
      if (v->last_state().safety == skein::SafetyState::Active) return true;
    return false;
  };
  while (!filtering() && swarm.k < sc.steps()) swarm.step();
  ASSERT_TRUE(filtering()) << "the swap through the leader must engage the safety filter";
  // Inboxes point into the bus's committed samples, which stay in place from step to step.
  std::map<int, skein::Inbox> inboxes;
  for (const auto& [id, v] : swarm.vehicles) inboxes[id] = swarm.bus.inbox_for(id);
  long allocations = 0, ticks = 0, avoiding_ticks = 0, filtered_ticks = 0;
  for (int n = 0; n < 100; ++n, ++swarm.k) {
    for (auto& [id, v] : swarm.vehicles) {
      const skein::VehicleStateMsg* m = nullptr;
      const long a = allocations_in([&] {
        m = &v->control(swarm.k, inboxes.at(id));
        v->advance();
      });
      allocations += a;
      ++ticks;
      avoiding_ticks += m->avoiding_id >= 0 ? 1 : 0;
      filtered_ticks += m->safety == skein::SafetyState::Active ? 1 : 0;
      EXPECT_EQ(a, 0) << "vehicle " << id << " (" << skein::to_string(v->role()) << ") step " << swarm.k;
      swarm.bus.publish(*m);
      for (const auto& r : v->references()) swarm.bus.publish(r);
    }
    swarm.bus.commit();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(avoiding_ticks, 0) << "the measured ticks include avoiding ones";
  EXPECT_GT(filtered_ticks, 0) << "and ones whose command the safety filter changed";
  EXPECT_EQ(ticks, 500);
}

TEST(Lqt, ReadsAPreviewThatIsABlockOfATallerMatrix) {
  const skein::Scenario sc = load("square_straight");
  const skein::FormationController c(sc);
  const int Np = sc.controller.horizon_steps;
  Eigen::MatrixXd tall(3, Np), packed(2, Np);
  for (int j = 0; j < Np; ++j) {
    tall.col(j) << 10.0 + 0.01 * j, 0.5, -99.0;  // row 2 is not part of the preview
    packed.col(j) = tall.col(j).head<2>();
  }
  const Eigen::Vector2d x(9.0, 0.0);
  skein::Lqt::Workspace ws;
  const double from_block = c.vertical().control(x, tall.topRows(2), &ws);
  const double from_packed = c.vertical().control(x, packed, &ws);
  EXPECT_EQ(from_block, from_packed);
}

TEST(Lqt, RejectsAStateOrPreviewOfTheWrongSize) {
  const skein::Scenario sc = load("square_straight");
  const skein::FormationController c(sc);
  skein::Lqt::Workspace ws;
  const Eigen::MatrixXd refs = Eigen::MatrixXd::Zero(2, 10);
  EXPECT_THROW(c.vertical().control(Eigen::Vector3d(1, 2, 3), refs, &ws), std::invalid_argument);
  EXPECT_THROW(c.vertical().control(Eigen::Vector2d(1, 2), Eigen::MatrixXd::Zero(3, 10), &ws), std::invalid_argument);
  EXPECT_THROW(c.vertical().control(Eigen::Vector2d(1, 2), Eigen::MatrixXd::Zero(2, 0), &ws), std::invalid_argument);
}

TEST(Lqt, ThrowsWhenTheRiccatiIterationCannotConverge) {
  // An unstable mode the input cannot reach: no stabilizing solution exists.
  plant::LinearModel d;
  d.A = Eigen::Matrix2d::Identity() * 1.5;
  d.B = Eigen::Vector2d(0.0, 0.0);
  skein::LqtSettings s;
  s.preview_steps = 10;
  s.output_weights = Eigen::Vector2d(1.0, 1.0);
  EXPECT_THROW(skein::Lqt(d, Eigen::MatrixXd::Identity(2, 2), s), std::runtime_error);
}
