#!/usr/bin/env bash
# The user's view of the repository: clones its committed HEAD into an empty temporary folder with no
# ../shared beside it (what anyone who clones it gets) and runs both README commands there, exactly as
# README.md writes them. Part of the test suite (scripts/test.sh runs it after ctest).
# Usage: bash scripts/plain_clone_check.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
mapfile -t commands < <(grep -E '^bash scripts/setup\.sh && bash scripts/[a-z_]+\.sh$' "$root/README.md")
if ((${#commands[@]} != 2)); then
  echo "plain_clone_check: expected the two README commands in $root/README.md, found ${#commands[@]}" >&2
  exit 1
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/rainflood_plain_clone.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
git clone -q "$root" "$tmp/rainflood"
cd "$tmp/rainflood"
if [[ -e ../shared ]]; then
  echo "plain_clone_check: $tmp/shared exists; expected a folder with nothing beside the clone" >&2
  exit 1
fi
echo "plain_clone_check: clone of $(git rev-parse --short HEAD) in $tmp/rainflood, no ../shared"
for cmd in "${commands[@]}"; do
  echo "plain_clone_check: running README command: $cmd"
  start=$SECONDS
  # The inner test suite leaves this check out, or it would clone itself for ever.
  if ! RAINFLOOD_SKIP_CLONE_CHECK=1 bash -c "$cmd"; then
    echo "plain_clone_check: FAILED in a plain clone: $cmd" >&2
    exit 1
  fi
  echo "plain_clone_check: passed in $((SECONDS - start)) s: $cmd"
done
echo "plain_clone_check: both README commands pass in a plain clone"
