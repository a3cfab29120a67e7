#!/usr/bin/env python3
"""Writes a level-flight scenario with one leader and N-1 followers on a grid behind it,
for the process-count and lockstep benchmarks.  Consensus on a ring graph (each follower
reads its two grid neighbours) unless --all-to-all.

usage: make_swarm.py N DURATION_S OUT.yaml [--all-to-all] [--no-avoidance] [--no-election] [--trajectory]
  --no-avoidance: collision avoidance and the safety filter off, so that each follower reads
  only its consensus neighbours and the leader (with either on, every vehicle reads every
  other's state).
  --no-election: a fixed leader; with the election on, every vehicle reads every other's
  state too (the heartbeats the election counts).
  --trajectory: reference_mode trajectory (the leader publishes its trajectory once a step
  and each follower derives its own reference) instead of one reference per follower.
"""
import sys

if any(a in ("-h", "--help") for a in sys.argv[1:]):
    print(__doc__.strip())
    sys.exit(0)
try:
    n, duration, out = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
except (IndexError, ValueError):
    print("make_swarm.py: expected N DURATION_S OUT.yaml (--help says more)", file=sys.stderr)
    sys.exit(2)
all_to_all = "--all-to-all" in sys.argv
no_avoidance = "--no-avoidance" in sys.argv
no_election = "--no-election" in sys.argv
trajectory = "--trajectory" in sys.argv
followers = list(range(1, n))
cols = max(1, round((n - 1) ** 0.5))
lines = [f"name: swarm{n}", f"description: Benchmark swarm, leader + {n - 1} followers on a 3 m grid, level flight.",
         f"duration_s: {duration}", "vehicles:", "  - {id: 0, role: leader, position_m: [0, 0, 10]}"]
lines += [f"  - {{id: {f}, role: follower}}" for f in followers]
lines += ["formation:", "  initial: grid", "  patterns:", "    grid:" if followers else "    grid: {}"]
for i, f in enumerate(followers):
    row, col = divmod(i, cols)
    lines.append(f"      {f}: [{-3.0 * (row + 1)}, {3.0 * (col - (cols - 1) / 2)}, 0]")
lines += ["path:", "  waypoints_m: [[0, 0], [1000, 0]]", "  cruise_speed_mps: 2.0", "  accel_mps2: 0.5",
          "  start_s: 2", "altitude:", "  initial_m: 10"]
if all_to_all or n < 4:
    lines += ["controller:", "  consensus: {gain: 0.3, graph: all}"]
else:
    graph = ", ".join(f"{f}: [{followers[i - 1]}, {followers[(i + 1) % len(followers)]}]"
                      for i, f in enumerate(followers))
    lines += ["controller:", f"  consensus: {{gain: 0.3, graph: {{{graph}}}}}"]
if no_election:
    lines += ["  election: false"]
if trajectory:
    lines += ["  reference_mode: trajectory"]
if no_avoidance:
    lines += ["avoidance:", "  enabled: false", "safety:", "  enabled: false"]
lines += ["criteria:", "  steady_rms_formation_error_m: 0.01", "  min_separation_m: 1.0"]
open(out, "w").write("\n".join(lines) + "\n")
