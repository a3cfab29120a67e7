#!/usr/bin/env bash
# The ROS 2 naming (dds.naming: ros2; docs/ros2.md):
#   1. a real-time flight at x4 of the default scenario passes, and a plain Cyclone
#      participant (skein-dds-topics, as any DDS tool) lists its topics and types exactly as
#      rmw_cyclonedds mangles them (rt/skein/vehicle_<id>/state,
#      skein_msgs::msg::dds_::VehicleState_, ...), and none of skein's own names;
#   2. its flight.mcap decodes against the IDL and against ros2/skein_msgs alike, and
#      equals its CSV;
#   3. a secure lockstep flight under the naming (the permissions name its topics) writes
#      exactly the CSV of the same scenario in skein sim.
source "$(dirname "$0")/lib.sh"
{ cat "$SRC/scenarios/square_turns.yaml"; printf 'dds:\n  naming: ros2\n'; } >"$WORK/ros2.yaml"
D=$(skein_domain 5)
"$BIN/skein-dds-topics" "$D" 12 >"$WORK/topics.txt" &
PIDS+=($!)
lister=$!
"$BIN/skein" run "$WORK/ros2.yaml" --mode realtime --speed 4 --domain "$D" --out "$WORK/rt" -q \
  || fail "realtime flight under ROS 2 naming exited $? (logs: $WORK/rt/logs)"
wait "$lister" || fail "skein-dds-topics failed"
sort -o "$WORK/topics.txt" "$WORK/topics.txt"
{
  printf 'rt/skein/mission skein_msgs::msg::dds_::MissionCommand_\n'
  printf 'rt/skein/presence skein_msgs::msg::dds_::Presence_\n'
  for i in 0 1 2 3; do printf 'rt/skein/vehicle_%s/state skein_msgs::msg::dds_::VehicleState_\n' $i; done
  for i in 1 2 3; do printf 'rt/skein/vehicle_%s/reference skein_msgs::msg::dds_::FormationReference_\n' $i; done
} | sort >"$WORK/expected.txt"
diff "$WORK/expected.txt" "$WORK/topics.txt" || fail "the topics and types a plain participant lists differ (above)"
pass "a plain Cyclone participant lists $(wc -l <"$WORK/topics.txt") topics, every one in rmw_cyclonedds' naming"
if command -v node >/dev/null; then
  "$SRC/tests/tools/mcap/check_flight.sh" "$WORK/rt" "$WORK/ros2.yaml" || fail "flight.mcap under ROS 2 naming"
fi

K="$WORK/keys"
"$BIN/skein" keys "$K" --scenario "$WORK/ros2.yaml" >/dev/null || fail "skein keys"
grep -q "rt/skein/vehicle_1/state" "$K/vehicle-1/permissions.xml" 2>/dev/null \
  || grep -rq "rt/skein/vehicle_1/state" "$K" || fail "the permissions do not name the ROS 2 topics"
"$BIN/skein" sim "$WORK/ros2.yaml" --out "$WORK/sim" -q --no-mcap || fail "skein sim"
"$BIN/skein" run "$WORK/ros2.yaml" --secure "$K" --mode lockstep --domain "$(skein_domain 6)" --out "$WORK/ls" -q \
  || fail "secure lockstep flight under ROS 2 naming exited $? (logs: $WORK/ls/logs)"
cmp "$WORK/sim/timeseries.csv" "$WORK/ls/timeseries.csv" || fail "the secure ROS 2-named flight differs from skein sim"
pass "a secure lockstep flight under ROS 2 naming equals skein sim"
