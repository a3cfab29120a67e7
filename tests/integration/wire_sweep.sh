#!/usr/bin/env bash
# The swarm on real delayed, jittered and lossy packets (skein sweep --wire: skein run in
# real time in a network namespace, skein-netem impairing every packet), a bounded grid on
# a 30 s triangle flight, each wire point beside the same point in the model:
#   200 ms +- 20 ms: passes the scenario's criteria doubled, no leader change, no state or
#                    reference lost, every follower tracking but for the start;
#   500 ms:          no leader change, separation kept, turn error within 2x of the model's;
#   500 ms with 30 % bursty loss: separation kept, no leader change, and the samples lost are
#                    what the line dropped, within the tolerance of a bursty binomial;
#   a killed leader at 200 ms +- 20 ms: one leader change, handed over within 1 s + 0.2 s.
# Needs root and netfilter queues; exits 77 (skipped) without them, saying which.
source "$(dirname "$0")/lib.sh"
[ "$(id -u)" = 0 ] || { echo "SKIP: needs root for network namespaces and netfilter queues"; exit 77; }
NS=skn$SKEIN_SLOT-sw
EXTRA_CLEANUP+=("ip netns del $NS 2>/dev/null")
# The flight: 30 s with its first turn; the waypoints beyond 30 s are not judged.
sed -e 's/^duration_s: .*/duration_s: 30/' -e '/max_waypoint_miss_m/d' "$SRC/scenarios/triangle_turns.yaml" > "$WORK/tri.yaml"
sweep() {  # sweep SCENARIO OUT ARGS...
  local scenario=$1 out=$2; shift 2
  set +e
  "$BIN/skein" sweep "$scenario" --wire --netns $NS --domain "$(skein_domain 18)" --queue $((120 + SKEIN_SLOT)) \
    --seeds 1 --out "$WORK/$out" -q "$@" 2> "$WORK/$out.err"
  local rc=$?
  set -e
  if [ $rc -gt 1 ]; then
    grep -q "netfilter queue\|NFQUEUE" "$WORK/$out.err" "$WORK/$out"/wire/*/netem.log 2>/dev/null &&
      { echo "SKIP: no netfilter queues here: $(cat "$WORK/$out.err")"; exit 77; }
    fail "skein sweep --wire exited $rc: $(cat "$WORK/$out.err")"
  fi
}
sweep "$WORK/tri.yaml" jitter --delay-ms 200 --jitter-ms 20 --loss 0
sweep "$WORK/tri.yaml" slow --delay-ms 500 --loss 0,0.3 --burst 5
# A killed leader on the wire (the scenario's fault at 16 s): one leader change, and the
# handover within 1 s plus the delay.
sed -e 's/^duration_s: .*/duration_s: 30/' -e '/max_waypoint_miss_m/d' -e '/steady_rms_formation_error_m/d' \
    "$SRC/scenarios/faults/leader_lost.yaml" > "$WORK/lost.yaml"
sweep "$WORK/lost.yaml" killed --delay-ms 200 --jitter-ms 20 --loss 0
python3 - "$WORK" <<'PY' || fail "the wire grid"
import csv, json, math, sys
work = sys.argv[1]
def rows(name):
    out = {}
    for r in csv.DictReader(open(f"{work}/{name}/sweep.csv")):
        out[(r["source"], float(r["delay_ms"]), float(r["loss"]))] = r
    return out
f = lambda r, k: float(r[k]) if r[k] != "" else math.nan
j, s = rows("jitter"), rows("slow")
crit = {"turn": 0.1, "sep": 1.0, "steady": 0.01}  # triangle_turns' criteria

w = j[("wire", 200.0, 0.0)]
print("200 +- 20 ms:", {k: w[k] for k in ("pass", "max_turn_formation_error_m", "leader_changes", "states_lost",
                                           "references_lost", "tracking_s", "hover_s")})
assert f(w, "max_turn_formation_error_m") <= 2 * crit["turn"], w
assert f(w, "steady_rms_formation_error_m") <= 2 * crit["steady"], w
assert f(w, "min_separation_m") >= crit["sep"], w
assert f(w, "leader_changes") == 0, w
assert f(w, "states_lost") == 0 and f(w, "references_lost") == 0, w
m = j[("model", 200.0, 0.0)]
assert f(w, "sent_kB_per_vehicle_s") > 0 and m["sent_kB_per_vehicle_s"] == "", (w, m)  # the writers' count, wire only
assert f(w, "tracking_s") >= 30 - 1.0, w  # hover only until the first reference has come

w, m = s[("wire", 500.0, 0.0)], s[("model", 500.0, 0.0)]
print("500 ms: wire turn", w["max_turn_formation_error_m"], "model", m["max_turn_formation_error_m"],
      "leader changes", w["leader_changes"], "lost", w["states_lost"], w["references_lost"])
assert f(w, "leader_changes") == 0, w
assert f(w, "min_separation_m") >= crit["sep"], w
assert f(w, "max_turn_formation_error_m") <= 2 * f(m, "max_turn_formation_error_m"), (w, m)
assert f(w, "states_lost") == 0 and f(w, "references_lost") == 0, w

w = s[("wire", 500.0, 0.3)]
summary = json.load(open(f"{work}/slow/wire/1/run/summary.json"))
topics = {t["topic"]: t for t in summary["link"]["topics"]}
st = topics["skein_state_*"]
n = st["received"] + st["lost"]
lost = st["lost"] / n
p = f(w, "line_loss")
# A Gilbert-Elliott line (mean burst B) correlates its losses: the variance of a rate over n
# samples is about (2B - 1) times the binomial one.
tol = 4 * math.sqrt((2 * 5 - 1) * p * (1 - p) / n)
print(f"500 ms, 30 % bursty: states lost {lost:.4f}, the line dropped {p:.4f} of its packets (tolerance {tol:.4f}); "
      f"leader changes {w['leader_changes']}, min separation {w['min_separation_m']} m")
assert abs(lost - p) <= tol, (lost, p, tol)
assert f(w, "min_separation_m") >= crit["sep"], w
assert f(w, "leader_changes") == 0, w

k = json.load(open(f"{work}/killed/wire/0/run/summary.json"))
changes = [x for x in k["faults"] if x["kind"] == "leader_change"]
print("a killed leader at 200 +- 20 ms:", [(c["from"], c["to"], c["handover_s"]) for c in changes])
assert len(changes) == 1 and changes[0]["handover_s"] <= 1.0 + 0.2 + 0.02, changes
PY
grep -q "Model: skein sim" "$WORK/jitter/index.html" || fail "the page does not say it shows the wire beside the model"
grep -q "^# wire, delay 500 ms" "$WORK/slow/by_loss.csv" && grep -q "^# model, delay 500 ms" "$WORK/slow/by_loss.csv" ||
  fail "the loss figure does not draw the wire's curve beside the model's"
ip netns list | grep -q "^$NS\b" && fail "the sweep left its namespace $NS"
pass "the wire grid holds"
