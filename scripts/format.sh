#!/usr/bin/env bash
# Formats every C++ file of the project with clang-format 16 and .clang-format.
#   bash scripts/format.sh           reformat in place
#   bash scripts/format.sh --check   change nothing; list unformatted files, exit 1 if any
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
formatter=${CLANG_FORMAT:-clang-format-16}
if ! command -v "$formatter" >/dev/null 2>&1; then
  echo "format.sh: $formatter not found (Debian: apt-get install clang-format-16)" >&2
  exit 2
fi
cd "$root"
mapfile -t files < <(find include apps examples bench tests fuzz -type f \( -name '*.hpp' -o -name '*.cpp' \) \
  -not -path '*/build*' | sort)
if [ "${1:-}" = "--check" ]; then
  # One process for the whole tree (a process per file takes minutes on a loaded machine);
  # clang-format names every file it would change.
  if out=$("$formatter" --style=file --dry-run --Werror "${files[@]}" 2>&1); then
    echo "format.sh: ${#files[@]} files formatted"
    exit 0
  fi
  printf '%s\n' "$out" | grep -oE '^[^:]+\.(hpp|cpp):' | sort -u | sed 's/:$//; s/^/not formatted: /'
  exit 1
fi
"$formatter" --style=file -i "${files[@]}"
echo "format.sh: formatted ${#files[@]} files"
