#!/usr/bin/env bash
# Formats every tracked C++ / CUDA source with the repository's .clang-format (clang-format 14).
#   scripts/format.sh            rewrite the files in place
#   scripts/format.sh --check    list the files that differ and exit 1 if any (CTest `format`)
set -euo pipefail
cd "$(dirname "$0")/.."
CF=${CLANG_FORMAT:-clang-format}
command -v "$CF" >/dev/null || { echo "format.sh: $CF not found (apt-get install clang-format)" >&2; exit 2; }
# other major versions format some constructs differently: the check only speaks for version 14
major=$("$CF" --version | sed -n 's/.*version \([0-9]*\).*/\1/p')
if [ "${1:-}" = "--check" ] && [ "$major" != "14" ]; then
  echo "format.sh: clang-format $major is not 14 (Debian 12's), check skipped"
  exit 77
fi
mapfile -t files < <(git ls-files '*.cc' '*.h' '*.cu' '*.cuh' 2>/dev/null || true)
if [ ${#files[@]} -eq 0 ]; then  # not a git checkout (a source tarball): every source below here
  mapfile -t files < <(find common kernels sim io rl apps tests bench \( -name '*.cc' -o -name '*.h' -o -name '*.cu' -o -name '*.cuh' \) | sort)
fi
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    if ! "$CF" --style=file "$f" | cmp -s - "$f"; then echo "not formatted: $f"; bad=1; fi
  done
  [ $bad -eq 0 ] && echo "format: ${#files[@]} files formatted as .clang-format says"
  exit $bad
fi
"$CF" --style=file -i "${files[@]}"
echo "formatted ${#files[@]} files"
