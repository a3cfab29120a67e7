// A thin RAII layer over the Cyclone DDS C API. Every entity is owned by one object and
// deleted with it; every return code is checked, and a failure throws DdsError naming the
// call and Cyclone's own text for the code (dds_strretcode).
//
// Deleting a participant deletes its children, so the objects here only ever delete what
// is still alive (Cyclone returns BAD_PARAMETER for an already-deleted handle, ignored).
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

namespace skein::dds {

class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& what, dds_return_t rc);
  dds_return_t code() const { return rc_; }

 private:
  dds_return_t rc_;
};

/// Returns rc when it is not an error, otherwise throws DdsError("what: <strretcode>").
dds_return_t check(dds_return_t rc, const char* what);

/// Owns one dds_entity_t.
class Entity {
 public:
  Entity() = default;
  Entity(dds_entity_t h, const char* what) : h_(check(h, what)) {}
  ~Entity() { reset(); }
  Entity(Entity&& o) noexcept : h_(std::exchange(o.h_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      reset();
      h_ = std::exchange(o.h_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  dds_entity_t get() const { return h_; }
  void reset() {
    if (h_ > 0) dds_delete(h_);
    h_ = 0;
  }

 private:
  dds_entity_t h_ = 0;
};

/// QoS builder; the table of what each topic uses is in qos.hpp and docs/architecture.md.
class Qos {
 public:
  Qos() : q_(dds_create_qos()) {}
  ~Qos() { dds_delete_qos(q_); }
  Qos(const Qos& o) : q_(dds_create_qos()) { dds_copy_qos(q_, o.q_); }
  Qos& operator=(const Qos&) = delete;
  Qos& reliable(dds_duration_t max_blocking = DDS_SECS(1)) {
    dds_qset_reliability(q_, DDS_RELIABILITY_RELIABLE, max_blocking);
    return *this;
  }
  Qos& best_effort() {
    dds_qset_reliability(q_, DDS_RELIABILITY_BEST_EFFORT, 0);
    return *this;
  }
  Qos& keep_last(int32_t depth) {
    dds_qset_history(q_, DDS_HISTORY_KEEP_LAST, depth);
    return *this;
  }
  Qos& keep_all() {
    dds_qset_history(q_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
    return *this;
  }
  Qos& transient_local() {
    dds_qset_durability(q_, DDS_DURABILITY_TRANSIENT_LOCAL);
    return *this;
  }
  const dds_qos_t* get() const { return q_; }

 private:
  dds_qos_t* q_;
};

struct Credentials;

class Participant {
 public:
  /// With credentials (security.hpp), a DDS Security participant: authenticated, access-
  /// controlled and encrypted as the governance says; without, a plain one. Without a
  /// CYCLONEDDS_URI it sets the shipped loopback configuration first (process.hpp).
  explicit Participant(dds_domainid_t domain, const Credentials* security = nullptr);
  dds_entity_t get() const { return e_.get(); }

 private:
  Entity e_;
};

/// A topic of IDL type T (descriptor from the idlc-generated code).
class Topic {
 public:
  Topic(const Participant& p, const dds_topic_descriptor_t* desc, const std::string& name,
        const Qos& qos);
  dds_entity_t get() const { return e_.get(); }
  const std::string& name() const { return name_; }

 private:
  Entity e_;
  std::string name_;
};

/// The distinct participants, other than the writer's own, of the readers a writer has
/// matched: the copies of each sample that go out by unicast (Cyclone sends one datagram
/// per participant's address; a reader in the writer's own participant is served in memory).
int remote_participants(dds_entity_t writer);

template <class T>
class Writer {
 public:
  Writer(const Participant& p, const Topic& t, const Qos& qos)
      : e_(dds_create_writer(p.get(), t.get(), qos.get(), nullptr), "dds_create_writer"),
        topic_(t.name()) {}
  /// Writes one sample. A reliable writer may block on a full history up to its
  /// max_blocking_time; returns false on that timeout (the caller decides to retry).
  /// The first write registers the sample's instance, and the writer holds it from then
  /// on. Unheld, Cyclone (0.10) creates the instance's key-map entry on each write of a
  /// writer that keeps no history (volatile best-effort) and frees it after, and the free
  /// wakes its gc thread: three futex calls and a context switch per write
  /// (docs/architecture.md). Every skein writer writes one instance, so one is held; another
  /// key written is merely not held.
  /// U: a type of the same topic's other encoding (a CompactVehicleState's, qos.hpp).
  template <class U = T>
  bool write(const U& sample) {
    if (!held_) {
      dds_instance_handle_t h = 0;
      check(dds_register_instance(e_.get(), &h, &sample), ("dds_register_instance on " + topic_).c_str());
      held_ = true;
    }
    const dds_return_t rc = dds_write(e_.get(), &sample);
    if (rc == DDS_RETCODE_TIMEOUT) return false;
    check(rc, ("dds_write on " + topic_).c_str());
    return true;
  }
  /// Unregisters (and, by the default lifecycle, disposes) the sample's instance.
  void unregister(const T& sample) {
    dds_unregister_instance(e_.get(), &sample);
    held_ = false;
  }
  /// Number of readers currently matched.
  int matched() const {
    dds_publication_matched_status_t st;
    check(dds_get_publication_matched_status(e_.get(), &st), "dds_get_publication_matched_status");
    return static_cast<int>(st.current_count);
  }
  /// The other processes' participants among the matched readers' (remote_participants),
  /// looked up again only when the matches changed.
  int remote_participants() {
    dds_publication_matched_status_t st;
    check(dds_get_publication_matched_status(e_.get(), &st), "dds_get_publication_matched_status");
    if (st.total_count != matches_seen_.first || st.current_count != matches_seen_.second) {
      matches_seen_ = {st.total_count, st.current_count};
      remote_ = skein::dds::remote_participants(e_.get());
    }
    return remote_;
  }
  dds_entity_t get() const { return e_.get(); }

 private:
  Entity e_;
  std::string topic_;
  bool held_ = false;  // the instance of the first write is registered
  std::pair<std::uint32_t, std::uint32_t> matches_seen_{0, 0};  // total, current
  int remote_ = 0;
};

template <class T>
class Reader {
 public:
  Reader(const Participant& p, const Topic& t, const Qos& qos)
      : e_(dds_create_reader(p.get(), t.get(), qos.get(), nullptr), "dds_create_reader"),
        topic_(t.name()) {}
  /// Takes everything available (with loans) and calls f(sample, info) for each sample,
  /// valid data or not (info.valid_data; key-only samples tell of disposed instances).
  /// Returns the number of samples taken.
  /// U: the C type of the topic's samples, when it is not T (a CompactVehicleState's, qos.hpp).
  template <class U = T, class F>
  int take(F&& f) {
    constexpr int kBatch = 32;
    int total = 0;
    for (;;) {
      void* samples[kBatch] = {nullptr};
      dds_sample_info_t infos[kBatch];
      const dds_return_t n = check(dds_take(e_.get(), samples, infos, kBatch, kBatch),
                                   ("dds_take on " + topic_).c_str());
      // The loan goes back on every path, also when f throws.
      struct Loan {
        dds_entity_t reader;
        void** samples;
        dds_return_t n;
        ~Loan() {
          if (n > 0) dds_return_loan(reader, samples, n);
        }
      } loan{e_.get(), samples, n};
      for (int i = 0; i < n; ++i) f(*static_cast<const U*>(samples[i]), infos[i]);
      total += n;
      if (n < kBatch) return total;
    }
  }
  /// As take, with each sample's serialized form as it came off the wire (CDR, its
  /// encapsulation header first): f(sample, info, bytes), for samples with data only (a
  /// key-only sample, of a disposed instance, is taken and dropped: its serialized form is
  /// untyped, and the C API offers no reader's type to decode it with). Cyclone hands over
  /// the received serialized data, and the sample is deserialized from it here.
  template <class U = T, class F>
  int take_cdr(F&& f) {
    constexpr int kBatch = 32;
    int total = 0;
    std::string bytes;
    for (;;) {
      ddsi_serdata* data[kBatch] = {nullptr};
      dds_sample_info_t infos[kBatch];
      const dds_return_t n = check(dds_takecdr(e_.get(), data, kBatch, infos, DDS_ANY_STATE),
                                   ("dds_takecdr on " + topic_).c_str());
      struct Refs {
        ddsi_serdata** data;
        dds_return_t n;
        ~Refs() {
          for (dds_return_t i = 0; i < n; ++i) ddsi_serdata_unref(data[i]);
        }
      } refs{data, n};
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        bytes.resize(ddsi_serdata_size(data[i]));
        ddsi_serdata_to_ser(data[i], 0, bytes.size(), bytes.data());
        U sample{};
        struct Free {
          const ddsi_sertype* type;
          U* sample;
          ~Free() { ddsi_sertype_free_sample(type, sample, DDS_FREE_CONTENTS); }
        } free_contents{data[i]->type, &sample};
        if (ddsi_serdata_to_sample(data[i], &sample, nullptr, nullptr))
          f(static_cast<const U&>(sample), infos[i], std::string_view(bytes));
      }
      total += n;
      if (n < kBatch) return total;
    }
  }
  int matched() const {
    dds_subscription_matched_status_t st;
    check(dds_get_subscription_matched_status(e_.get(), &st), "dds_get_subscription_matched_status");
    return static_cast<int>(st.current_count);
  }
  dds_entity_t get() const { return e_.get(); }
  const std::string& topic() const { return topic_; }

 private:
  Entity e_;
  std::string topic_;
};

/// A waitset with one read condition (any new sample) per attached reader.
class WaitSet {
 public:
  explicit WaitSet(const Participant& p);
  void attach(dds_entity_t reader);
  /// Blocks until data may be available or the timeout passes; returns true when triggered.
  bool wait(dds_duration_t timeout);

 private:
  Entity ws_;
  std::vector<Entity> conditions_;
};

/// The DDS participant of the writer of a sample a reader took (zero when unknown).
dds_guid_t writer_participant(dds_entity_t reader, dds_instance_handle_t publication);
inline bool same(const dds_guid_t& a, const dds_guid_t& b) { return std::memcmp(a.v, b.v, sizeof a.v) == 0; }
inline bool known(const dds_guid_t& a) { return !same(a, dds_guid_t{}); }

/// Wall clock (CLOCK_REALTIME) in ns: the clock the swarm's common epoch is given in.
std::int64_t wall_ns();
/// Sleeps until the wall clock reaches t_ns, or a signal arrives (returns at once when past).
void sleep_until_wall(std::int64_t t_ns);

}  // namespace skein::dds
