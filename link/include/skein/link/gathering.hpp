// When a relay publishes the states it has gathered (skein-relay, docs/scale.md "The relay").
//
// A relay serves a set of vehicles. Their states arrive one by one; the relay holds them and
// publishes them together as one batch. It publishes when
//   - every live vehicle of its set has a state waiting (a vehicle is live while it has
//     been heard within live_ns), or
//   - the oldest waiting state has waited window_ns,
// whichever comes first. In a swarm that steps together the first rule closes each batch as
// the last vehicle of the step is heard; the window bounds what a silent or late vehicle
// costs the others. Pure: the caller gives the wall clock.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <vector>

namespace skein {

struct GatherRule {
  std::int64_t window_ns = 5'000'000;  // the longest a state waits in the relay
  std::int64_t live_ns = 200'000'000;  // a vehicle heard within this is waited for

  void validate() const {
    if (window_ns <= 0) throw std::invalid_argument("the gathering window must be positive");
    if (live_ns <= 0) throw std::invalid_argument("the live time must be positive");
  }
};

class Gathering {
 public:
  /// ids: the vehicles of the relay's set (each at most once).
  Gathering(const std::vector<int>& ids, GatherRule rule);
  /// A state of vehicle id arrived at now_ns (an id outside the set is ignored).
  void arrived(int id, std::int64_t now_ns);
  /// Whether the batch is due at now_ns (never while nothing waits).
  bool due(std::int64_t now_ns) const;
  /// When the window closes: the time the oldest waiting state was heard plus the window;
  /// INT64_MAX while nothing waits.
  std::int64_t window_closes_ns() const;
  /// The batch went out at now_ns: nothing waits any more.
  void published(std::int64_t now_ns);
  /// The number of vehicles with a state waiting.
  int waiting() const { return waiting_; }
  /// The batches closed because every live vehicle was in them, and by the window.
  std::int64_t closed_complete() const { return complete_; }
  std::int64_t closed_by_window() const { return by_window_; }

 private:
  struct Member {
    int id;
    std::int64_t heard_ns = INT64_MIN / 2;  // never
    bool waiting = false;
  };
  std::vector<Member> members_;  // by id
  GatherRule rule_;
  int waiting_ = 0;
  std::int64_t oldest_ns_ = INT64_MAX;
  std::int64_t complete_ = 0, by_window_ = 0;
};

}  // namespace skein
