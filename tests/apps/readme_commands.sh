#!/usr/bin/env bash
# The README's `aimpath` commands, run exactly as written: the ```sh block under "The
# `aimpath` command", top to bottom, in a scratch folder where `aimpath demo --out
# out/demo` (what `make demo` runs) has written its files. Every line must succeed.
# The one thing changed is the listener's port: the README's (`listen --port N`, and N
# wherever the block names it) becomes one the kernel just gave as free, so that runs on
# one host at the same time do not collide.
#   readme_commands.sh AIMPATH README
set -euo pipefail
aimpath=$(realpath "$1") readme=$(realpath "$2")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
block=$(awk '/^## The `aimpath` command/{in_section=1; next}
             in_section && /^## /{exit}
             in_section && /^```sh$/{in_block=1; next}
             in_block && /^```$/{exit}
             in_block{print}' "$readme")
[[ -n "$block" ]] || { echo "readme_commands: no \`\`\`sh block under 'The aimpath command' in $readme" >&2; exit 1; }
mkdir -p "$work/bin"
ln -s "$aimpath" "$work/bin/aimpath"
cd "$work"
aimpath_quiet() { "$aimpath" "$@" > /dev/null; }
aimpath_quiet demo --out out/demo
if [[ $block =~ listen\ --port\ ([0-9]+) ]]; then
  readme_port=${BASH_REMATCH[1]}
  # `listen --port 0` binds a free port and names it; it is free again once listen ends.
  port=$("$aimpath" listen --port 0 --duration 0.01 2>&1 >/dev/null |
         sed -n 's/^listen: on [^ ]*:\([0-9][0-9]*\),.*/\1/p')
  [[ -n "$port" ]] || { echo "readme_commands: no free port from 'aimpath listen --port 0'" >&2; exit 1; }
  block=$(sed -E "s/--port $readme_port\b/--port $port/g; s/:$readme_port\b/:$port/g" <<< "$block")
fi
# A background job of the block (the listener) ends with the block, whatever happens.
script="set -euo pipefail
trap 'kill \$(jobs -p) 2> /dev/null || true' EXIT
set -x
$block
wait"
PATH="$work/bin:$PATH" timeout 300 bash -c "$script"
echo "readme_commands: $(grep -c '^aimpath ' <<< "$block") aimpath lines ran as written"
