#!/usr/bin/env bash
# The Debian packages per host role: cpack builds them from this build tree; each holds what its
# host needs and depends on the Debian libraries it links; their units verify from the extracted
# tree. Skips (77) without cpack or dpkg-deb.
set -u
build="$1"
for tool in cpack dpkg-deb; do
  command -v "$tool" > /dev/null || { echo "$tool not installed (skipped)"; exit 77; }
done
# Paths inside the packages follow the build's install prefix (/usr unless configured otherwise).
prefix=$(sed -n 's/^CMAKE_INSTALL_PREFIX:PATH=//p' "$build/CMakeCache.txt")
p=".${prefix:-/usr}"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
(cd "$build" && cpack -G DEB -B "$out" > "$out/cpack.log" 2>&1) || { cat "$out/cpack.log"; exit 1; }
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; fi; }
pi=$(ls "$out"/ceac-pi_*.deb 2>/dev/null | head -1)
laptop=$(ls "$out"/ceac-laptop_*.deb 2>/dev/null | head -1)
common=$(ls "$out"/ceac-common_*.deb 2>/dev/null | head -1)
check "ceac-pi package built" '[ -n "$pi" ]'
check "ceac-laptop package built" '[ -n "$laptop" ]'
check "ceac-common package built" '[ -n "$common" ]'
[ $fail -eq 0 ] || exit 1
files_pi=$(dpkg-deb -c "$pi")
files_laptop=$(dpkg-deb -c "$laptop")
files_common=$(dpkg-deb -c "$common")
check "pi has the controller" 'grep -q "$p/bin/ceac-controller$" <<< "$files_pi"'
check "pi has the tracker" 'grep -q "$p/bin/ceac-tracker$" <<< "$files_pi"'
check "pi has /etc/ceac/controller.yaml" 'grep -q "./etc/ceac/controller.yaml$" <<< "$files_pi"'
check "pi has its unit" 'grep -q "lib/systemd/system/ceac-controller.service$" <<< "$files_pi"'
check "pi has no task server" '! grep -q "ceac-task$" <<< "$files_pi"'
check "laptop has the CLI" 'grep -q "$p/bin/ceac$" <<< "$files_laptop"'
check "laptop has no controller" '! grep -q "ceac-controller$" <<< "$files_laptop"'
# The installed task.yaml names the installed task data (the source's ../experiment/... is
# relative to the file, which in /etc/ceac named nothing: ceac-task refuses a missing paths_dir).
task_yaml=$(dpkg-deb --fsys-tarfile "$laptop" | tar -xO ./etc/ceac/task.yaml)
check "laptop's task.yaml names the installed paths" \
  'grep -q "^paths_dir: ${prefix:-/usr}/share/ceac/paths" <<< "$task_yaml" && grep -q "$p/share/ceac/paths/" <<< "$files_laptop"'
check "laptop's task.yaml names the installed layouts" \
  'grep -q "^layouts_dir: ${prefix:-/usr}/share/ceac/layouts" <<< "$task_yaml" && grep -q "$p/share/ceac/layouts/" <<< "$files_laptop"'
check "pi depends on Fast DDS" 'dpkg-deb -f "$pi" Depends | grep -q "libfastrtps"'
check "pi's configs are conffiles" 'dpkg-deb -I "$pi" conffiles | grep -q "^/etc/ceac/controller.yaml$"'
check "pi depends on adduser" 'dpkg-deb -f "$pi" Depends | grep -q "adduser"'
# ceac-clock: one binary in ceac-common, which both hosts' packages depend on; a unit on each.
check "common has ceac-clock" 'grep -q "$p/bin/ceac-clock$" <<< "$files_common"'
check "pi has no ceac-clock binary" '! grep -q "bin/ceac-clock$" <<< "$files_pi"'
check "laptop has no ceac-clock binary" '! grep -q "bin/ceac-clock$" <<< "$files_laptop"'
check "pi depends on ceac-common" 'dpkg-deb -f "$pi" Depends | grep -q "ceac-common"'
check "laptop depends on ceac-common" 'dpkg-deb -f "$laptop" Depends | grep -q "ceac-common"'
check "pi has the clock unit" 'grep -q "lib/systemd/system/ceac-clock.service$" <<< "$files_pi"'
check "laptop has the reference clock unit" \
  'grep -q "lib/systemd/system/ceac-clock-reference.service$" <<< "$files_laptop"'
check "laptop carries the tracker PC's reader" \
  'grep -q "share/ceac/tracker-pc/ceac_openvr_reader.py$" <<< "$files_laptop"'
# The installed units, from the extracted packages.
root="$out/root"
dpkg-deb -x "$pi" "$root" && dpkg-deb -x "$laptop" "$root" && dpkg-deb -x "$common" "$root"
if command -v systemd-analyze > /dev/null; then
  units="$root/${p#./}/lib/systemd/system"
  # The host's own units (sysinit.target, network-online.target, ...) that ours depend on.
  mkdir -p "$root/lib/systemd/system"
  cp -an /lib/systemd/system/. "$root/lib/systemd/system/" 2> /dev/null || true
  msgs=$(systemd-analyze verify --man=no --root="$root" "$units"/ceac-*.service \
    "$units"/ceac-*.target 2>&1)
  ours=$(grep -F "ceac" <<< "$msgs" || true)
  check "installed units verify: $ours" '[ -z "$ours" ]'
fi
[ $fail -eq 0 ] && echo "packages: $(basename "$pi") $(basename "$laptop") $(basename "$common")"
exit $fail
