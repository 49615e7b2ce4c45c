#!/usr/bin/env bash
# The console live on the simulator (run under xvfb-run with Mesa's software renderer):
# `aimpath console --sim` runs the pipeline-cleaning scenario in real time, its controller
# on a loopback port. A script sets the two targets from the simulated camera, plans the
# transect along the pipe's crown between them, checks (a transit from where the
# controller reports the arm), executes to DONE over the link, and the arm's joints the
# controller then reports match the plan's last sample; the camera panel's picture
# changes when the camera pans (live video); a second run stopped after 3 s ends in HOLD
# with the arm at rest.
# usage: console_live.sh AIMPATH SCREENSHOT_CHECK WORK_DIR
set -euo pipefail
aimpath=$1 check=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
cd "$work"
export LIBGL_ALWAYS_SOFTWARE=1

cat > live.txt <<'SCRIPT'
# the scenario's own aims (data/scenarios/pipeline-cleaning.json), pressed one by one
pan_tilt -26.55 47.95
target
pan_tilt 26.55 47.95
target
mode transect
speed 0.05
slow_down on
plan
check
execute
arm_state
screenshot before_pan.png
pan 20
screenshot after_pan.png
pan -20
check
execute
stop_after 3
wait 1
arm_state
SCRIPT

"$aimpath" console --sim pipeline-cleaning --script live.txt --screenshot live.png 2> console.log || {
  cat console.log >&2
  exit 1
}
cat console.log >&2

# The first run: DONE, at the plan's last sample within 0.02 rad (the servo's world-fixed
# compensation re-solves the joints for the vehicle's drift: a few mrad).
first=$(grep -m1 'arm_state: ' console.log)
echo "$first" | grep -q 'state DONE;' || { echo "first run not DONE: $first" >&2; exit 1; }
difference=$(echo "$first" | sed -n 's/.*largest difference \([0-9.]*\) rad.*/\1/p')
awk -v d="$difference" 'BEGIN { exit !(d != "" && d <= 0.02) }' ||
  { echo "the arm ended $difference rad from the plan's last sample" >&2; exit 1; }
echo "first run: DONE, $difference rad from the plan's last sample"

# The video is live: panning changes the camera panel's picture.
"$check" video_differs before_pan.png after_pan.png before_pan.view.json

# The second run, stopped: HOLD and the arm at rest (|qd| < 0.01 rad/s).
second=$(grep 'arm_state: ' console.log | sed -n 2p)
echo "$second" | grep -q 'state HOLD;' || { echo "stopped run not in HOLD: $second" >&2; exit 1; }
speed=$(echo "$second" | sed -n 's/.* speed \([0-9.]*\) rad\/s.*/\1/p')
awk -v s="$speed" 'BEGIN { exit !(s != "" && s < 0.01) }' || { echo "the arm moves at $speed rad/s after STOP" >&2; exit 1; }
grep -q 'stop_after: STOP' console.log
echo "stopped run: HOLD, arm at $speed rad/s"
