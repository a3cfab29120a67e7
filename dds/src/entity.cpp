#include "skein/dds/entity.hpp"

#include <algorithm>
#include <ctime>

#include "skein/dds/security.hpp"
#include "skein/process/process.hpp"

namespace skein::dds {

DdsError::DdsError(const std::string& what, dds_return_t rc)
    : std::runtime_error(what + ": " + dds_strretcode(rc)), rc_(rc) {}

dds_return_t check(dds_return_t rc, const char* what) {
  if (rc < 0) throw DdsError(what, rc);
  return rc;
}

Participant::Participant(dds_domainid_t domain, const Credentials* security) {
  // Never Cyclone's built-in default (multicast on the external interface): without a
  // CYCLONEDDS_URI every participant of skein uses the shipped loopback configuration.
  process::use_default_dds_config();
  Qos qos;
  if (security) apply_credentials(*security, const_cast<dds_qos_t*>(qos.get()));
  e_ = Entity(dds_create_participant(domain, qos.get(), nullptr),
              security ? "dds_create_participant with DDS Security (the credentials were checked: see Cyclone's log)"
                       : "dds_create_participant (is CYCLONEDDS_URI a valid configuration?)");
}

Topic::Topic(const Participant& p, const dds_topic_descriptor_t* desc, const std::string& name,
             const Qos& qos)
    : e_(dds_create_topic(p.get(), desc, name.c_str(), qos.get(), nullptr),
         ("dds_create_topic " + name).c_str()),
      name_(name) {}

WaitSet::WaitSet(const Participant& p) : ws_(dds_create_waitset(p.get()), "dds_create_waitset") {}

void WaitSet::attach(dds_entity_t reader) {
  Entity rc(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
  check(dds_waitset_attach(ws_.get(), rc.get(), rc.get()), "dds_waitset_attach");
  conditions_.push_back(std::move(rc));
}

bool WaitSet::wait(dds_duration_t timeout) {
  return check(dds_waitset_wait(ws_.get(), nullptr, 0, timeout), "dds_waitset_wait") > 0;
}

dds_guid_t writer_participant(dds_entity_t reader, dds_instance_handle_t publication) {
  dds_guid_t g{};
  if (dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader, publication)) {
    g = e->participant_key;
    dds_builtintopic_free_endpoint(e);
  }
  return g;
}

int remote_participants(dds_entity_t writer) {
  dds_guid_t own{};
  dds_get_guid(dds_get_participant(writer), &own);
  std::vector<dds_instance_handle_t> handles(64);
  dds_return_t n = dds_get_matched_subscriptions(writer, handles.data(), handles.size());
  if (n > static_cast<dds_return_t>(handles.size())) {
    handles.resize(static_cast<std::size_t>(n));
    n = dds_get_matched_subscriptions(writer, handles.data(), handles.size());
  }
  std::vector<dds_guid_t> seen;
  for (dds_return_t i = 0; i < std::min<dds_return_t>(n, static_cast<dds_return_t>(handles.size())); ++i) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(writer, handles[static_cast<std::size_t>(i)]);
    if (!e) continue;
    const dds_guid_t p = e->participant_key;
    dds_builtintopic_free_endpoint(e);
    if (!same(p, own) && std::none_of(seen.begin(), seen.end(), [&](const dds_guid_t& q) { return same(p, q); }))
      seen.push_back(p);
  }
  return static_cast<int>(seen.size());
}

std::int64_t wall_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

void sleep_until_wall(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(t_ns % 1000000000LL);
  clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr);  // EINTR: caller checks its flags
}

}  // namespace skein::dds
