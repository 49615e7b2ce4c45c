#!/usr/bin/env bash
# The console end to end on the demo scene (run under xvfb-run with Mesa's software
# renderer): a scripted run sets the transect's targets from their pan/tilt angles, plans,
# checks and writes a screenshot; its TRAJ.json equals `aimpath plan` on the same rays byte
# for byte, and the screenshot shows the targets and the path where the view's own matrices
# put them. A bad script line exits 3 naming the file and line.
# usage: console_screenshot.sh AIMPATH SCREENSHOT_CHECK WORK_DIR
set -euo pipefail
aimpath=$1 check=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
cd "$work"
export LIBGL_ALWAYS_SOFTWARE=1

"$aimpath" demo --out demo > demo.log 2>&1
"$check" script demo/targets_transect.json demo/mesh.ply console.json > script.txt
"$aimpath" console --script script.txt --screenshot shot.png 2> console.log || {
  cat console.log >&2
  exit 1
}
cat console.log >&2
"$aimpath" plan --surface demo/mesh.ply --targets demo/targets_transect.json --mode transect --bridge-gaps \
  -o cli.json 2> plan.log
cmp console.json cli.json
echo "console.json == cli.json (aimpath plan), $(wc -c < cli.json) bytes"
"$check" verify shot.png shot.view.json cli.json

printf 'target\nfly away\n' > bad.txt
set +e
"$aimpath" console --script bad.txt --screenshot never.png 2> bad.log
rc=$?
set -e
if [[ $rc -ne 3 ]] || ! grep -q "^aimpath: bad.txt:2: unknown action 'fly'" bad.log || [[ -e never.png ]]; then
  echo "bad script: exit $rc, stderr:" >&2
  cat bad.log >&2
  exit 1
fi
echo "bad script: exit 3, $(head -c 60 bad.log)"
