#!/usr/bin/env bash
# Three hosts (network namespaces on a bridge, each with its own Cyclone configuration) and a
# different impairment on each link, on real packets (scripts/three_hosts.sh): A -> B 50 ms,
# A -> C 300 ms, B -> C 20 % bursty loss; host C's clock 20 ms ahead.
# Asserted: the flight passes its criteria with no leader change, each follower's measured
# reference latency (link.hpp, timeseries.csv link_latency_s) is what its link adds (the
# delay less the one step of the step rule, plus host C's offset, within 2 steps), and the
# B -> C line dropped 20 % of its packets within a bursty binomial's tolerance.
source "$(dirname "$0")/lib.sh"
set +e
bash "$SRC/scripts/three_hosts.sh" --bin "$BIN" --out "$WORK/3h" > "$WORK/3h.out" 2>&1
rc=$?
set -e
cat "$WORK/3h.out"
[ $rc -eq 77 ] && { echo "SKIP: $(tail -1 "$WORK/3h.out")"; exit 77; }
[ $rc -eq 0 ] || fail "three_hosts.sh exited $rc"
python3 - "$WORK/3h" <<'PY' || fail "the three hosts"
import csv, json, math, os, re, sys
d = sys.argv[1]
s = json.load(open(d + "/monitor/summary.json"))
assert s["pass"], s["criteria"]
assert not [f for f in s["faults"] if f["kind"] == "leader_change"], s["faults"]
rows = list(csv.DictReader(open(d + "/monitor/timeseries.csv")))[250:]  # after 5 s
# A sample delayed by d is first used at the step after it arrives: (ceil(d / dt) - 1) dt
# beyond the step rule. Host C's clock is 20 ms ahead, which its steps count as delay.
expect = {1: 0.04, 2: 0.04, 3: 0.32}
for v, x in expect.items():
    vals = [float(r[f"v{v}_link_latency_s"]) for r in rows if r[f"v{v}_link_latency_s"]]
    mean = sum(vals) / len(vals)
    print(f"vehicle {v}: measured reference latency {mean:.3f} s (its link adds {x:.2f} s beyond the step rule)")
    assert abs(mean - x) <= 0.03, (v, mean, x)
logs = [open(f"{d}/logs/{f}").read() for f in os.listdir(d + "/logs") if f.startswith("netem-")]
lossy = [l for l in logs if "loss 0.200" in l]
assert len(lossy) == 1, logs
n, k = map(int, re.search(r"done: (\d+) packets, (\d+) dropped", lossy[0]).groups())
p = k / n
tol = 4 * math.sqrt((2 * 5 - 1) * 0.2 * 0.8 / n)  # a Gilbert-Elliott line of mean burst 5
print(f"B -> C dropped {p:.4f} of {n} packets (0.2 +- {tol:.4f})")
assert abs(p - 0.2) <= tol, (p, tol)
PY
pass "three hosts, three impairments: PASS, no leader change"
