#!/bin/sh
# Applies .clang-format to every C++ file of ours (`make format`), or with --check lists
# the files it would change and exits 1 (the `format` ctest).
# Usage: tools/format.sh [--check] [SOURCE_ROOT]
mode=apply
[ "$1" = --check ] && { mode=check; shift; }
root=${1:-$(dirname "$0")/..}
cd "$root" || exit 2
clang_format=$(command -v clang-format || command -v clang-format-14) ||
  { echo "format: clang-format not found (apt-get install clang-format)"; exit 2; }
files=$(find executive models plugins bench tests tools -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' \) \
          -not -path '*/node_modules/*' | sort)
if [ $mode = apply ]; then
  echo "$files" | xargs "$clang_format" -i --style=file
  exit 0
fi
# One clang-format for every file (a process per file took 30 s of the test suite); each
# unformatted file is named by its "FILE:LINE:COL: error: code should be clang-formatted".
report=$(echo "$files" | xargs "$clang_format" --style=file --dry-run -Werror 2>&1 >/dev/null)
bad=$(printf '%s\n' "$report" | sed -n 's/^\(.*\):[0-9]*:[0-9]*: error: .*/\1/p' | sort -u)
if [ -n "$bad" ]; then
  printf '%s\n' "$bad" | sed 's/^\(.*\)$/format: \1 is not formatted (run: make format)/'
  exit 1
fi
if [ -n "$report" ]; then
  printf '%s\n' "$report"
  echo "format: clang-format failed"
  exit 1
fi
echo "format: $(echo "$files" | wc -l) files formatted"
