#!/bin/sh
# The installed package works from outside the tree: installs BUILD_DIR into a scratch
# prefix, moves that prefix (the package must be relocatable), builds the example plugin
# modules against it with find_package(kestrel CONFIG REQUIRED), runs their schedule with
# the INSTALLED kestrel and checks what the modules report. SCRATCH_DIR is created afresh
# and removed at the end, pass or fail; its fixed path keeps the example's compile lines the
# same from run to run, so a compiler launcher (ccache) can reuse them.
# Usage: install_test.sh BUILD_DIR EXAMPLE_DIR SCRATCH_DIR CXX_COMPILER [COMPILER_LAUNCHER]
set -u
build=$(cd "$1" && pwd) || exit 1
example=$(cd "$2" && pwd) || exit 1
tmp=$3
cxx=$4
launcher=${5:-}
case $tmp in
  */package_test.tmp) ;;
  *) echo "install_test.sh: SCRATCH_DIR must end in /package_test.tmp (got '$tmp')"; exit 2 ;;
esac
rm -rf "$tmp"
mkdir -p "$tmp" || exit 1
trap 'rm -rf "$tmp"' EXIT
trap 'exit 1' INT TERM

# run WHAT command...: runs it with its output in $tmp/log; on failure prints both, exits 1.
run() {
  what=$1
  shift
  if ! "$@" >"$tmp/log" 2>&1; then
    cat "$tmp/log"
    echo "FAIL: $what: $*"
    exit 1
  fi
}
fail() {
  echo "FAIL: $*"
  exit 1
}

run "install" cmake --install "$build" --prefix "$tmp/staged"
mv "$tmp/staged" "$tmp/prefix"
prefix=$tmp/prefix
[ -x "$prefix/bin/kestrel" ] || fail "no bin/kestrel in the installed tree"
[ -f "$prefix/include/kestrel/executive/plugin.hpp" ] || fail "no executive/plugin.hpp installed"
config=$(find "$prefix" -name kestrelConfig.cmake)
[ -n "$config" ] || fail "no kestrelConfig.cmake installed"
# Relocatable: nothing in the package points back at the build or the source tree.
source_root=$(cd "$example/../../.." && pwd)  # tests/package/plugin_module -> the tree
if grep -rlF -e "$build" -e "$source_root" "$(dirname "$config")"; then
  fail "the installed CMake package names the build or source tree"
fi

launcher_flag=
[ -n "$launcher" ] && launcher_flag="-DCMAKE_CXX_COMPILER_LAUNCHER=$launcher"
run "configure the example" cmake -S "$example" -B "$tmp/example" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS="-Wall -Wextra -Werror" $launcher_flag
found=$(grep "^kestrel_DIR:" "$tmp/example/CMakeCache.txt")
case $found in
  "kestrel_DIR:PATH=$prefix/"*) ;;
  *) fail "find_package(kestrel) did not find the installed package (got '$found')" ;;
esac
run "build the example" cmake --build "$tmp/example" -j 2

cd "$tmp/example" || exit 1
run "kestrel run ticks.yaml" "$prefix/bin/kestrel" run "$example/ticks.yaml" --out "$tmp/run"
grep -qF "kestrel: ticks: completed (exit 0)" "$tmp/log" ||
  { cat "$tmp/log"; fail "the run did not complete"; }
summary=$tmp/run/summary.json
[ -s "$summary" ] || fail "no summary.json"
# What ticks.yaml says the modules must report (its comment derives the numbers).
expect() {  # TASK KEY VALUE: summary.json's task TASK reports KEY = VALUE
  tr -d ' \n' <"$summary" | grep -q "\"$1\":{[^}]*\"$2\":$3[,}]" ||
    { cat "$summary"; fail "summary.json: $1.$2 is not $3"; }
}
expect source published 100
expect sum jobs 10
expect sum items 90
expect sum sum 12015
echo "package: installed and moved; example built with find_package(kestrel);" \
  "its modules run by the installed kestrel"
