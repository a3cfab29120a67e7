#!/usr/bin/env bash
# The committed files that scripts make are what those scripts make now: the ROS 2
# interfaces (scripts/ros2_interfaces.py, from idl/skein.idl) and the committed compose
# swarm (scripts/compose.py: docker/compose.yaml, compose.bad-link.yaml, cyclonedds-compose.xml).
set -euo pipefail
SRC=$(cd "$(dirname "$0")/../.." && pwd)
cd "$SRC"
python3 scripts/ros2_interfaces.py --check
s=scenarios/square_turns.yaml
python3 scripts/compose.py $s --dir docker --check docker/compose.yaml
python3 scripts/compose.py $s --dir docker --netem "2=--delay-ms 200 --jitter-ms 20" --check docker/compose.bad-link.yaml
python3 scripts/compose.py $s --config --check docker/cyclonedds-compose.xml
echo "ok: ros2/skein_msgs, idl/ros2 and docker/compose*.yaml are what their scripts make"
