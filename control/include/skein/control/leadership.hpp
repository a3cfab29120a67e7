// Who leads (docs/faults.md). Heartbeats are the vehicles' state samples (and, for the
// leader, its references); a vehicle is live while its newest sample is younger than
// controller.leader_timeout_s beyond the margin measured on its link (link.hpp). Every state
// and reference carries the leadership term its sender follows or leads, and every state
// whether its sender has lost its leader (`leader_lost`, the pre-vote).
//
// Each vehicle, at each step, from what it has heard:
//   1. adopt: a live leader with a higher term, or the same term and a lower id, is the
//      leader (no split brain: two leaders of one term resolve to the lower id);
//   2. a leader that is not the one adopted steps down (a stale leader that comes back, or
//      the higher id of a tie);
//   3. a follower whose leader is not live elects the lowest id among the live followers
//      and itself; if that is itself it takes the lead with term + 1, else it waits for
//      that vehicle's references (and follows the old horizon meanwhile). A takeover needs
//      a quorum: more than half of the swarm live, itself included, so that a minority cut
//      off by a partition holds (and hovers) instead of electing a leader of its own; and
//      a pre-vote (Raft's PreVote): more than half of the swarm, itself included, live
//      followers of the same term that say they too have lost the leader. A leader that is
//      slow or lossy to one follower but heard by the others is not replaced: evidence
//      that it is gone, not late, is a majority that cannot hear it.
// The swarm that votes is its witnesses (controller.election_witnesses, docs/scale.md): the
// W lowest ids, every vehicle in a swarm of W or fewer. "More than half" is of the W, the
// candidate is the lowest live witness (the lowest live follower of all, whenever one
// witness lives), and only a witness takes over; so no vehicle need hear more than the W and
// its leader. A partition then elects on the side that holds most witnesses.
// Deterministic: the same heard set gives the same answer in every vehicle.
#pragma once

#include <cstdint>
#include <vector>

#include "skein/link/messages.hpp"

namespace skein {

struct Heard {
  int id = 0;
  Role role = Role::Follower;
  std::uint32_t term = 0;
  std::int64_t step = -1;  // of its newest sample; -1: never heard
  bool leader_lost = false;  // it says it has lost the leader of its view (term)
  bool votes = true;         // a witness: counted in the quorum, and a candidate
};

struct Leadership {
  int leader = 0;
  std::uint32_t term = 0;
};

struct ElectionResult {
  Role role = Role::Follower;
  Leadership view;
  bool took_over = false;
  bool stepped_down = false;
  bool leader_lost = false;  // a follower whose leader is not live (its pre-vote)
};

/// One step of the rule above for vehicle `self` (its role and view before the step),
/// `heard` the newest of every other vehicle heard, `live_steps` the liveness horizon in
/// steps, `voters` the number of witnesses, `self_votes` whether self is one.
ElectionResult elect(int self, Role role, Leadership view, const std::vector<Heard>& heard, std::int64_t k,
                     std::int64_t live_steps, int voters, bool self_votes = true);

}  // namespace skein
