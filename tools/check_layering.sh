#!/bin/sh
# The dependency rules of docs/CONTRIBUTING.md, checked on every #include "..." of ours.
# Usage: tools/check_layering.sh [SOURCE_ROOT]. Prints each broken rule as FILE:LINE and
# exits 1 when there is one.
#   executive/base/  includes only executive/base/
#   executive/ core  includes only executive/ (never models/ or plugins/)
#   models/          includes only models/ and executive/base/
#   plugins/<x>/     never includes plugins/<y>/ (plugins/messages/ aside)
#   executive/cli/, executive/flight/ (the composition root: the program and its flight
#                    tools) include executive/ and models/, never a plugin header
#                    (plugins/messages/ aside)
root=${1:-$(dirname "$0")/..}
cd "$root" || exit 2
status=0
fail() { echo "layering: $1: $2"; status=1; }

includes() {  # FILE:LINE:PATH for every quoted include under the given folders
  grep -rnE --include='*.hpp' --include='*.cpp' --include='*.h' '^[[:space:]]*#[[:space:]]*include[[:space:]]+"' "$@" 2>/dev/null |
    sed -E 's/^([^:]+):([0-9]+):.*#[[:space:]]*include[[:space:]]+"([^"]+)".*/\1:\2:\3/'
}

for entry in $(includes executive/base); do
  inc=${entry##*:}
  case $inc in executive/base/*) ;; executive/*|models/*|plugins/*) fail "${entry%:*}" "base includes $inc" ;; esac
done
for entry in $(includes executive | grep -v '^executive/base/' | grep -v '^executive/cli/' | grep -v '^executive/flight/'); do
  inc=${entry##*:}
  case $inc in models/*|plugins/*) fail "${entry%:*}" "executive core includes $inc" ;; esac
done
for entry in $(includes models); do
  inc=${entry##*:}
  case $inc in executive/base/*|models/*) ;; executive/*|plugins/*) fail "${entry%:*}" "models/ includes $inc" ;; esac
done
for entry in $(includes plugins); do
  file=${entry%%:*}
  inc=${entry##*:}
  own=$(echo "$file" | cut -d/ -f2)
  case $inc in
    plugins/messages/*|plugins/$own/*) ;;
    plugins/*) fail "${entry%:*}" "plugin '$own' includes another plugin's $inc" ;;
  esac
done
for entry in $(includes executive/cli executive/flight); do
  inc=${entry##*:}
  case $inc in plugins/messages/*) ;; plugins/*) fail "${entry%:*}" "the composition root includes plugin header $inc" ;; esac
done
[ $status = 0 ] && echo "layering: every include follows the rules"
exit $status
