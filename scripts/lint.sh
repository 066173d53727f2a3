#!/usr/bin/env bash
# The lint job: clang-format and clang-tidy on the C++ files (.cpp/.hpp) changed since BASE.
#   usage: scripts/lint.sh [BASE]        BASE defaults to ${LINT_BASE:-HEAD~1}
# Compares the working tree with the fork point of BASE and HEAD (git merge-base), so a branch
# is linted against where it left BASE and uncommitted edits to tracked files are included.
# CUDA sources (.cu/.cuh) and generated files are not linted.
# Environment:
#   BUILD_DIR           build directory holding compile_commands.json (default: build, from the
#                       repository root); configure and build it first (scripts/test.sh does), so
#                       that the generated headers (protobuf, core/version.hpp) exist
#   LINT_FORMAT_STRICT  1: clang-format findings fail the job (default: reported only)
#   LINT_JOBS           parallel clang-tidy processes (default: nproc)
#   CLANG_FORMAT, CLANG_TIDY   the tools (default: clang-format, clang-tidy; written for 14)
# Exit status: 0 clean, 1 on any failing finding, a missing tool or a missing build database.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
root_physical=$(cd "$root" && pwd -P)
cd "$root"
base=${1:-${LINT_BASE:-HEAD~1}}
build=${BUILD_DIR:-build}
format_strict=${LINT_FORMAT_STRICT:-0}
jobs=${LINT_JOBS:-$(nproc)}
clang_format=${CLANG_FORMAT:-clang-format}
clang_tidy=${CLANG_TIDY:-clang-tidy}

missing=()
for tool in "$clang_format" "$clang_tidy"; do
  command -v "$tool" >/dev/null 2>&1 || missing+=("$tool")
done
if ((${#missing[@]} > 0)); then
  echo "lint: ${missing[*]} not found (Debian: apt-get install clang-format clang-tidy, or run scripts/setup.sh)" >&2
  exit 1
fi

# Which files. A BASE that does not resolve because HEAD has no parent (a fresh clone with one
# commit: HEAD~1 does not exist) is not an error: lint the files of HEAD's own commit instead; in
# a shallow clone, where HEAD's parent is simply not fetched, that would be the whole tree, so
# lint nothing. Any other BASE that does not resolve is a mistake and fails.
if base_commit=$(git rev-parse --verify --quiet "$base^{commit}"); then
  fork=$(git merge-base "$base_commit" HEAD 2>/dev/null || echo "$base_commit")
  echo "lint: files changed since $base ($(git rev-parse --short "$fork"))"
  changed=$(git diff --name-only --diff-filter=ACMR "$fork" -- '*.cpp' '*.hpp')
elif git rev-parse --verify --quiet 'HEAD^{commit}' >/dev/null && git rev-parse --verify --quiet 'HEAD^' >/dev/null; then
  echo "lint: $base is not a commit here" >&2
  exit 1
elif [[ $(git rev-parse --is-shallow-repository) == true ]]; then
  echo "lint: $base does not resolve in this shallow clone (fetch with --depth 2 or more); nothing to lint"
  changed=""
else
  echo "lint: $base does not resolve (a one-commit history?); linting the files of HEAD's own commit"
  changed=$(git diff-tree --root --no-commit-id --name-only -r --diff-filter=ACMR HEAD -- '*.cpp' '*.hpp')
fi
files=()
while IFS= read -r f; do
  [[ -n $f && -f $f ]] || continue
  case $f in
    build*/* | */generated/* | *.pb.*) continue ;;  # generated (protobuf, configured headers)
  esac
  files+=("$f")
done <<<"$changed"
sources=()
for f in ${files[@]+"${files[@]}"}; do [[ $f == *.cpp ]] && sources+=("$f"); done
echo "lint: ${#files[@]} changed C++ files (${#sources[@]} .cpp)"
if ((${#files[@]} == 0)); then
  echo "lint: OK (nothing to check)"
  exit 0
fi

tmp=$(mktemp -d /tmp/mppi-lint.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

# clang-format. The tree was written by hand before .clang-format existed and was never
# reformatted in one go (that would bury the history under a whitespace commit): files are
# formatted one by one as they are touched. So format drift is reported but fails the job only
# with LINT_FORMAT_STRICT=1; fix a file with `clang-format -i FILE`.
format_findings=0
format_files=()
for f in "${files[@]}"; do
  n=$("$clang_format" --dry-run --Werror "$f" 2>&1 | grep -c -- '-Wclang-format-violations' || true)
  if ((n > 0)); then
    format_findings=$((format_findings + n))
    format_files+=("$f ($n)")
  fi
done
if ((format_findings > 0)); then
  echo "clang-format: $format_findings places to reformat in ${#format_files[@]} files:"
  printf '  %s\n' "${format_files[@]}"
  echo "  (see them: $clang_format --dry-run FILE; fix: $clang_format -i FILE)"
else
  echo "clang-format: clean"
fi

# clang-tidy on the changed .cpp files that the build compiles (headers are checked through
# them, as far as .clang-tidy's HeaderFilterRegex reaches). Findings always fail the job.
tidy_findings=0
tidy_failed=0
skipped=()
tidy=()
if ((${#sources[@]} > 0)); then
  db="$build/compile_commands.json"
  if [[ ! -f $db ]]; then
    echo "lint: $db missing: configure and build first (cmake -S . -B $build -G Ninja && cmake --build $build)" >&2
    exit 1
  fi
  for f in "${sources[@]}"; do
    if grep -qF -e "\"file\": \"$root/$f\"" -e "\"file\": \"$root_physical/$f\"" "$db"; then
      tidy+=("$f")
    else
      skipped+=("$f")
    fi
  done
  if ((${#skipped[@]} > 0)); then
    echo "clang-tidy: not in $db (not built in this configuration), skipped: ${skipped[*]}"
  fi
  if ((${#tidy[@]} > 0)); then
    echo "clang-tidy: ${#tidy[@]} files, $jobs at a time"
    export clang_tidy build tmp
    # One output file per source (slashes as __), printed in order once all are done.
    # shellcheck disable=SC2016  # expanded by the inner sh
    printf '%s\0' "${tidy[@]}" | xargs -0 -P "$jobs" -I{} sh -c \
      'o="$tmp/$(printf %s "$1" | sed "s|/|__|g")"; "$clang_tidy" -p "$build" --quiet "$1" >"$o.out" 2>&1; echo $? >"$o.rc"' \
      _ {}
    declare -A seen=()
    for f in "${tidy[@]}"; do
      o="$tmp/$(printf %s "$f" | sed 's|/|__|g')"
      rc=$(cat "$o.rc")
      # The diagnostics, without the "N warnings generated" chatter.
      grep -v -E -e '^[0-9]+ (warnings?|errors?)( and [0-9]+ errors?)? generated\.$' \
        -e '^Suppressed [0-9]+ warnings' -e '^Use -header-filter=' \
        "$o.out" >"$o.diag" || true
      if [[ $rc != 0 ]] || grep -q ': \(warning\|error\): ' "$o.diag"; then
        tidy_failed=$((tidy_failed + 1))
        echo "--- clang-tidy $f (exit $rc)"
        cat "$o.diag"
      fi
      # A header finding is counted once, however many changed sources include the header.
      while IFS= read -r line; do
        key=${line%%: *}:${line##*[}
        [[ -n ${seen[$key]+x} ]] && continue
        seen[$key]=1
        tidy_findings=$((tidy_findings + 1))
      done < <(grep -E '^[^ ]+:[0-9]+:[0-9]+: (warning|error): .*\[[^]]+\]$' "$o.diag" || true)
      if [[ $rc != 0 ]] && ! grep -qE ': (warning|error): ' "$o.diag"; then
        tidy_findings=$((tidy_findings + 1))  # failed without a diagnostic line: count the failure
      fi
    done
  fi
fi

echo "lint summary: clang-format $format_findings (in ${#format_files[@]} files$(
  ((format_strict == 1)) && echo ", strict" || echo ", not failing: LINT_FORMAT_STRICT=1 makes it fail"
)); clang-tidy $tidy_findings findings in $tidy_failed of ${#tidy[@]} sources (${#skipped[@]} skipped)"
if ((tidy_findings > 0 || tidy_failed > 0)) || ((format_strict == 1 && format_findings > 0)); then
  echo "lint: FAILED"
  exit 1
fi
echo "lint: OK"
