#!/usr/bin/env bash
# The README's "Building it into other software", as a user would follow it: installs the
# build tree into a temporary prefix, writes the README's ```cmake block, unchanged, as the
# CMakeLists.txt of a project outside the tree with tests/install/main.cpp as its main.cpp,
# then configures, builds and runs it. The program uses the installed headers and
# libraries (std::span-taking API: C++20 must come with the targets) and opens the
# installed arm model under share/aimpath/arms; the format docs must be in share/aimpath/doc.
#   check-install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build_dir=$1 source_dir=$2
readme=$source_dir/README.md
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

fail() { echo "check-install: $*" >&2; exit 1; }
# Prints a file when a step fails, so ctest's output shows why.
run() {
  local log=$1; shift
  if ! "$@" > "$log" 2>&1; then
    cat "$log" >&2
    fail "failed: $*"
  fi
}

# The README's cmake blocks: the lines between a line "```cmake" and the next "```".
mkdir -p "$work/consumer"
blocks=$(awk '/^```cmake[[:space:]]*$/ { n++ } END { print n + 0 }' "$readme")
[[ $blocks == 1 ]] || fail "$readme: expected exactly one \`\`\`cmake block, found $blocks"
awk '/^```cmake[[:space:]]*$/ { inside = 1; next }
     inside && /^```/ { inside = 0; closed = 1; next }
     inside { print }
     END { exit closed ? 0 : 1 }' "$readme" > "$work/consumer/CMakeLists.txt" ||
  fail "$readme: the \`\`\`cmake block is not closed"
cp "$source_dir/tests/install/main.cpp" "$work/consumer/main.cpp"

run "$work/install.log" cmake --install "$build_dir" --prefix "$work/prefix"
for doc in formats.md protocol.md; do
  [[ -s $work/prefix/share/aimpath/doc/$doc ]] || fail "not installed: share/aimpath/doc/$doc"
done
run "$work/configure.log" cmake -S "$work/consumer" -B "$work/build" -G Ninja \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_CXX_FLAGS="${CONSUMER_CXX_FLAGS:-}"
run "$work/build.log" cmake --build "$work/build"

# The README names the executable; whatever it is called, there is exactly one.
mapfile -t programs < <(find "$work/build" -maxdepth 1 -type f -perm -u+x)
[[ ${#programs[@]} == 1 ]] || fail "expected one executable in the consumer's build, found ${#programs[@]}"
"${programs[0]}" "$work/prefix"
