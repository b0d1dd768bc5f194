#!/usr/bin/env bash
# The shipped systemd units pass `systemd-analyze verify` (syntax, known keys, executables that
# exist), in their build-tree variant. Any message is a failure: systemd reports an unknown key
# as a warning and still exits 0. Skips (77) where systemd-analyze is not installed.
set -u
dir="$1"
if ! command -v systemd-analyze > /dev/null; then
  echo "systemd-analyze not installed: units not verified (skipped)"
  exit 77
fi
out=$(systemd-analyze verify --man=no "$dir"/*.service "$dir"/*.target 2>&1)
rc=$?
# Lines about the host's own units (not ours) are not ours to fix.
ours=$(printf '%s\n' "$out" | grep -F "$dir" || true)
if [ $rc -ne 0 ] || [ -n "$ours" ]; then
  printf 'systemd-analyze verify (exit %d):\n%s\n' "$rc" "$out"
  exit 1
fi
echo "$(ls "$dir" | wc -l) units verified"
