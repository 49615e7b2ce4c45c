#!/usr/bin/env bash
# The command line's outputs, byte for byte: runs a fixed list of `aimpath` commands (the
# built-in demo, then plan/smooth/ik/reach/mesh/plane on its files and on the real scans,
# and malformed input) in a scratch folder, and writes one report: each command's exit
# code, its stdout and stderr in full, and the SHA-256 of every file it wrote.
#   run.sh AIMPATH REAL_DATA_DIR REPORT [EXPECTED]
# With EXPECTED, the report is compared with it and the exit status is the comparison's.
# tests/apps/golden/expected.txt is that report from the commands as they were when the
# workflow moved into the operation stage; CTest compares the two (GoldenOutputs), so a
# change of any output shows as a diff. After a change of behaviour that is meant, the
# report is written anew with `run.sh build/release/apps/aimpath/aimpath tests/data/real
# tests/apps/golden/expected.txt`, and its diff goes into the commit.
set -uo pipefail
# Progress lines depend on the machine's speed (a step over a second shows): none here.
export AIMPATH_QUIET=1
aimpath=$(realpath "$1") real=$(realpath "$2") report=$(realpath -m "$3") expected=${4:+$(realpath "$4")}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
out=$work/.report.txt
: > "$out"

step() {  # step NAME ARGS...: runs aimpath ARGS, records exit code, streams, new files
  local name=$1; shift
  find . -type f ! -name '.*' -print0 | xargs -0 -r sha256sum | LC_ALL=C sort -k2 > "$work/.before"
  "$aimpath" "$@" > "$work/.stdout" 2> "$work/.stderr"
  local code=$?
  {
    printf '## %s\n$ aimpath %s\nexit %d\n' "$name" "$*" "$code"
    printf -- '-- stdout\n'; cat "$work/.stdout"
    printf -- '-- stderr\n'; cat "$work/.stderr"
    printf -- '-- files\n'
    find . -type f ! -name '.*' -print0 | xargs -0 -r sha256sum | LC_ALL=C sort -k2 |
      { grep -vxF -f "$work/.before" || true; } | sed 's/^/  /'
    printf '\n'
  } >> "$out"
}

step demo demo --out demo
step plan-flat plan --surface demo/scan.ply --targets demo/targets_flat.json --mode flat --step 0.02 \
  -o flat.json --csv flat.csv --svg flat.svg
step plan-transect plan --surface demo/mesh.ply --targets demo/targets_transect.json --mode transect \
  --bridge-gaps -o transect.json --svg transect.svg
step plan-template plan --surface demo/mesh.ply --targets demo/targets_template.json --mode template \
  --template '0.06*sin(45*x)' -o template.json --svg template.svg
step plan-auto plan --surface demo/mesh.ply --targets demo/targets_transect.json --bridge-gaps -o auto.json
step plan-face plan --surface demo/mesh.ply --targets demo/targets_transect.json --mode transect \
  --bridge-gaps --orientation face -o face.json
step plan-cloud plan --surface demo/scan_organized.ply --targets demo/targets_template.json --mode template \
  --template '0.03*sin(30*x)' --standoff 0.01 -o cloud.json
step reach reach transect.json -o reach.json --csv reach.csv --svg reach.svg
step reach-stdout reach flat.json
step reach-place reach transect.json --place --slow-down --moved transect_moved.json -o place.json
step reach-place-fast reach transect.json --place -o never_place.json
step reach-moved reach transect_moved.json -o reach_moved.json
step smooth smooth template.json --speed 0.05 -o timed.json --csv timed.csv
step smooth-flat smooth flat.json --speed 0.05 --accel 0.2 -o timed_flat.json
step smooth-jerk smooth flat.json --speed 0.05 --accel 0.2 --jerk 0.5 -o timed_jerk.json
step ik ik timed.json --slow-down --hull none -o joints.json --csv joints.csv
step ik-template-hull ik timed.json --slow-down -o never_template.json
step ik-flat ik timed_flat.json -o joints_flat.json
step ik-mount ik timed_flat.json --mount "0.3 0 -0.9 180 0 0" -o joints_mount.json
step ik-jerk ik timed_jerk.json --approach 0.03 --approach-speed 0.02 -o joints_jerk.json --csv joints_jerk.csv
step ik-transit ik timed_flat.json --hull box --transit-from stow -o joints_transit.json
step ik-surface ik timed_flat.json --hull box --surface demo/mesh.ply -o joints_surface.json
step ik-collision ik timed_flat.json --surface demo/mesh.ply --clearance 0.06 -o never_collision.json
step plane plane demo/scan.ply
step mesh mesh demo/scan.ply -o mesh_again.ply
cp "$real/cube.ply" cube.ply  # named relative to the scratch folder in every message
printf '{"rays":[{"origin":[0.5,0.5,1],"direction":[0,0,-1]}]}\n' > cube_ray.json
step plan-cube plan --surface cube.ply --targets cube_ray.json --mode transect -o cube.json
step plan-cube-face plan --surface cube.ply --targets cube_ray.json --mode transect --orientation face \
  -o cube_face.json
step plan-missing plan --surface missing.ply --targets cube_ray.json -o never.json
step plan-no-template plan --surface demo/mesh.ply --targets demo/targets_template.json --mode template -o never.json
printf '{"rays":[{"origin":[5,5,1],"direction":[0,0,1]}]}\n' > away.json
step plan-miss plan --surface demo/mesh.ply --targets away.json --mode transect -o never.json
step smooth-bad smooth demo/summary.json --speed 0.05 -o never.json
step ik-bad ik flat.json -o never.json
step reach-bad-mount reach flat.json --mount "1 2 3"

# The workdir's name never reaches the report: every path above is relative.
cp "$out" "$report"
if [[ -n "$expected" ]]; then
  diff -u "$expected" "$report" && echo "golden: every output as expected"
fi
