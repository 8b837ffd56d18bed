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
status=0
for f in $files; do
  if ! "$clang_format" --style=file --dry-run -Werror "$f" >/dev/null 2>&1; then
    echo "format: $f is not formatted (run: make format)"
    status=1
  fi
done
[ $status = 0 ] && echo "format: $(echo "$files" | wc -l) files formatted"
exit $status
