#!/bin/sh
# The layering check must fail on each broken rule: builds a tree that breaks each one
# alone and expects tools/check_layering.sh to name it, then a tree that breaks none.
check=$1
tmp=$(mktemp -d) || exit 2
trap 'rm -rf "$tmp"' EXIT
expect_fail() {  # NAME FILE INCLUDE
  rm -rf "$tmp/t" && mkdir -p "$tmp/t/$(dirname "$2")"
  printf '#include "%s"\n' "$3" > "$tmp/t/$2"
  out=$("$check" "$tmp/t") && { echo "FAIL: $1 passed the check"; exit 1; }
  echo "$out" | grep -q "$2:1" || { echo "FAIL: $1 not named: $out"; exit 1; }
  echo "ok: $1 refused ($out)"
}
expect_fail "model includes core" models/scene/a.cpp executive/plugin.hpp
expect_fail "model includes plugin" models/scene/a.hpp plugins/messages/messages.hpp
expect_fail "plugin includes plugin" plugins/mpc/a.cpp plugins/perception/depth_processor.hpp
expect_fail "core includes models" executive/a.cpp models/scene/scene.hpp
expect_fail "core includes plugins" executive/a.hpp plugins/messages/messages.hpp
expect_fail "base includes core" executive/base/a.hpp executive/plugin.hpp
expect_fail "program includes plugin" executive/cli/a.cpp plugins/mpc/mpc_planner.hpp
expect_fail "flight tools include plugin" executive/flight/a.hpp plugins/mpc/mpc_planner.hpp
rm -rf "$tmp/t" && mkdir -p "$tmp/t/models/a" "$tmp/t/plugins/mpc" "$tmp/t/executive/cli" "$tmp/t/executive/flight"
printf '#include "executive/base/params.hpp"\n#include "models/b/b.hpp"\n' > "$tmp/t/models/a/a.cpp"
printf '#include "plugins/messages/messages.hpp"\n#include "plugins/mpc/x.hpp"\n#include "executive/plugin.hpp"\n#include "models/a/a.hpp"\n' > "$tmp/t/plugins/mpc/a.cpp"
printf '#include "executive/runner.hpp"\n#include "models/a/a.hpp"\n' > "$tmp/t/executive/cli/a.cpp"
# The flight tools are not the executive core: they may include models/ and plugins/messages/.
printf '#include "executive/runner.hpp"\n#include "models/a/a.hpp"\n#include "plugins/messages/messages.hpp"\n' > "$tmp/t/executive/flight/a.cpp"
"$check" "$tmp/t" || { echo "FAIL: a tree following the rules was refused"; exit 1; }
