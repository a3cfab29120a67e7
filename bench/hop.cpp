// bench_hop: where the time of one state sample's hop goes, between two processes, with
// skein's own type, topic, QoS and conversion (bench/swarm_bench.sh section 8).
//   bench_hop pub --domain D --seconds S   writes a VehicleState on skein_state_1 at 50 Hz,
//                                          stamped (source_time_ns) just before dds_write;
//                                          --twice: and another right after it, timed apart;
//                                          --unheld: dds_write without the instance held
//   bench_hop sub --domain D --seconds S   reads them two ways at once:
//     arrival  a data-available listener, run by Cyclone's receive thread the moment the
//              sample is in the reader (it reads, marking the sample read);
//     take     the application's path: a waitset wakes the main thread, which takes.
// The subscriber prints, in µs from the stamp: arrival p50/p99 and take p50/p99; the
// publisher prints the write call's own duration and, of it, the conversion's (to_wire).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <vector>

#include <CLI/CLI.hpp>

#include "skein/dds/convert.hpp"
#include "skein/dds/entity.hpp"
#include "skein/dds/qos.hpp"

namespace sd = skein::dds;

namespace {

constexpr std::size_t kMax = 1 << 16;
std::vector<std::int64_t> g_arrival(kMax, 0), g_source(kMax, 0);

void on_data(dds_entity_t reader, void*) {
  const std::int64_t now = sd::wall_ns();
  void* samples[16] = {nullptr};
  dds_sample_info_t infos[16];
  const dds_return_t n = dds_read_mask(reader, samples, infos, 16, 16, DDS_NOT_READ_SAMPLE_STATE);
  for (int i = 0; i < n; ++i) {
    if (!infos[i].valid_data) continue;
    const auto* s = static_cast<const skein_msg_VehicleState*>(samples[i]);
    const std::size_t k = s->sequence_no % kMax;
    g_arrival[k] = now;
    g_source[k] = s->source_time_ns;
  }
  if (n > 0) dds_return_loan(reader, samples, n);
}

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_hop: one state sample's hop between two processes, split into arrival and take"};
  std::string role;
  int domain = 0;
  double seconds = 10;
  app.add_option("ROLE", role, "pub or sub")->required()->check(CLI::IsMember({"pub", "sub"}));
  app.add_option("--domain", domain, "A DDS domain of this run's slot (scripts/slot.sh)")->required();
  app.add_option("--seconds", seconds, "How long")->capture_default_str();
  bool twice = false, unheld = false;
  app.add_flag("--twice", twice, "pub: write a second sample right after each one and time it too (a warm write)");
  app.add_flag("--unheld", unheld,
               "pub: call dds_write directly, without the instance registered (as skein did before: Cyclone then "
               "creates and frees the instance on every write)");
  CLI11_PARSE(app, argc, argv);
  sd::Participant pp(domain);
  const sd::Qos q = sd::state_qos(sd::ClockMode::Realtime);
  sd::Topic t(pp, &skein_msg_VehicleState_desc, sd::state_topic(1), q);
  const std::int64_t end = sd::wall_ns() + static_cast<std::int64_t>(seconds * 1e9);
  if (role == "pub") {
    sd::Writer<skein_msg_VehicleState> w(pp, t, q);
    skein::VehicleStateMsg m;
    m.vehicle_id = 1;
    std::uint32_t seq = 0;
    std::vector<double> write_us, convert_us, second_us;
    auto write = [&](const skein_msg_VehicleState& wire) {
      if (unheld)
        sd::check(dds_write(w.get(), &wire), "dds_write");
      else
        w.write(wire);
    };
    for (std::int64_t next = sd::wall_ns() + 500'000'000; next < end; next += 20'000'000) {
      sd::sleep_until_wall(next);
      m.step = seq;
      m.sequence = ++seq;
      skein_msg_VehicleState wire{};
      const std::int64_t t0 = sd::wall_ns();
      sd::to_wire(m, sd::WireStamp{0, t0}, &wire);
      const std::int64_t t_converted = sd::wall_ns();
      write(wire);
      write_us.push_back(static_cast<double>(sd::wall_ns() - t0) * 1e-3);
      convert_us.push_back(static_cast<double>(t_converted - t0) * 1e-3);
      if (twice) {
        m.sequence = ++seq;
        const std::int64_t t1 = sd::wall_ns();
        sd::to_wire(m, sd::WireStamp{0, t1}, &wire);
        write(wire);
        second_us.push_back(static_cast<double>(sd::wall_ns() - t1) * 1e-3);
      }
    }
    std::printf("write call (to_wire + dds_write): p50 %.1f us p99 %.1f us, %zu samples; to_wire alone p50 %.1f us\n",
                pct(write_us, 0.5), pct(write_us, 0.99), write_us.size(), pct(convert_us, 0.5));
    if (!second_us.empty()) std::printf("second write right after: p50 %.1f us p99 %.1f us\n", pct(second_us, 0.5), pct(second_us, 0.99));
    return 0;
  }
  dds_listener_t* l = dds_create_listener(nullptr);
  dds_lset_data_available(l, on_data);
  sd::Entity reader(dds_create_reader(pp.get(), t.get(), q.get(), l), "dds_create_reader");
  dds_delete_listener(l);
  sd::Entity ws(dds_create_waitset(pp.get()), "dds_create_waitset");
  sd::Entity rc(dds_create_readcondition(reader.get(), DDS_ANY_STATE), "dds_create_readcondition");
  sd::check(dds_waitset_attach(ws.get(), rc.get(), rc.get()), "dds_waitset_attach");
  std::vector<double> arrival, take;
  while (sd::wall_ns() < end) {
    dds_waitset_wait(ws.get(), nullptr, 0, DDS_MSECS(100));
    void* samples[16] = {nullptr};
    dds_sample_info_t infos[16];
    const dds_return_t n = dds_take(reader.get(), samples, infos, 16, 16);
    const std::int64_t now = sd::wall_ns();
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* s = static_cast<const skein_msg_VehicleState*>(samples[i]);
      take.push_back(static_cast<double>(now - s->source_time_ns) * 1e-3);
      const std::size_t k = s->sequence_no % kMax;
      if (g_source[k] == s->source_time_ns) arrival.push_back(static_cast<double>(g_arrival[k] - s->source_time_ns) * 1e-3);
    }
    if (n > 0) dds_return_loan(reader.get(), samples, n);
  }
  std::printf("arrival (listener in the receive thread): p50 %.0f us p99 %.0f us, %zu samples\n", pct(arrival, 0.5),
              pct(arrival, 0.99), arrival.size());
  std::printf("take (waitset wake-up, then dds_take):    p50 %.0f us p99 %.0f us, %zu samples\n", pct(take, 0.5),
              pct(take, 0.99), take.size());
  return 0;
}
