#!/usr/bin/env bash
# egotrack_node's throughput on 30 Hz 640x480 input with the node pinned to one core
# (docs/ros.md, "Throughput"). Run from the repository root after the ros build:
#   docs/ros/measure_rate.sh [RATE_HZ=30] [SECONDS=30] [WIDTHxHEIGHT=640x480]
#   FRAMES=../shared/data/mot17-mini/MOT17-05-FRCNN/img1 docs/ros/measure_rate.sh 30 20
# (FRAMES: publish that folder's images, looped, instead of a generated sequence.)
# It starts its own rosmaster on a free port, generates a sequence (egotrack synth), runs the
# node under `taskset -c 0` with one worker thread (~threads: 1), publishes from core 1, and
# prints what the node's diagnostics counted.
set -euo pipefail
rate=${1:-30}
seconds=${2:-30}
size=${3:-640x480}
build=${BUILD:-build-ros}
work=$(mktemp -d)
trap 'kill ${node_pid:-} ${master_pid:-} 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$work"' EXIT

port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://127.0.0.1:$port/ ROS_IP=127.0.0.1 ROS_HOME=$work/ros_home
frames=${FRAMES:-$work/frames}
[ -n "${FRAMES:-}" ] || "$build/bin/egotrack" synth "$frames" --frames 60 --size "$size" --seed 5 --quiet
/usr/bin/rosmaster --core -p "$port" >"$work/master.log" 2>&1 &
master_pid=$!
sleep 2
taskset -c 0 "$build/lib/egotrack/egotrack_node" _threads:=1 >"$work/node.log" 2>&1 &
node_pid=$!
taskset -c 1 "$build/bin/egotrack_ros_rate" "$frames" "$rate" "$seconds"
# The node's own CPU time (user + system), apart from the wall time other jobs stretch.
read -r -a stat < "/proc/$node_pid/stat"
echo "node CPU time: $(( (stat[13] + stat[14]) * 1000 / $(getconf CLK_TCK) )) ms (user + system, all threads)"
echo "node log (warnings):"
grep -E 'WARN|ERROR' "$work/node.log" | tail -3 || true
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
