#!/bin/sh
# Builds an arm64 (aarch64) sysroot for cross-building the Pi's set (docs/deployment.md,
# "Cross-building for the Pi") from Debian 12's arm64 packages, without touching the build
# host's packages.
#
#   deploy/tools/make_arm64_sysroot.sh [SYSROOT]      default: build-arm64-sysroot
#
# Why not `dpkg --add-architecture arm64` + `apt-get install libfoo-dev:arm64`: Debian 12's
# multiarch -dev packages conflict with the host's own (libyaml-cpp-dev, libopencv-dev and
# libplplot-dev would be removed). Instead, apt runs with a private configuration (its own
# sources, lists, cache and an empty dpkg status, architecture arm64) only to resolve and
# download the packages; each one is unpacked with `dpkg-deb -x` into SYSROOT. No maintainer
# script runs, nothing is registered with the host's dpkg, and no root is needed (apt's
# sandbox user aside).
#
# Fixed up afterwards, so that the cross toolchain (cmake/aarch64-linux-gnu.cmake) can use it:
#   - merged /usr: lib -> usr/lib, as on an installed Debian 12;
#   - absolute symlinks (libfoo.so -> /lib/...) are made relative to SYSROOT;
#   - Debian's CMake package configs hold absolute /usr paths (IMPORTED_LOCATION
#     "/usr/lib/aarch64-linux-gnu/libfastcdr.so.1...", _IMPORT_PREFIX "/usr"): they are rewritten
#     to ${CMAKE_SYSROOT}/usr, which the toolchain file sets, so the sysroot stays relocatable.
# fastcdr/config.h lives in usr/include/aarch64-linux-gnu: Debian's cross g++ searches that
# multiarch directory under --sysroot itself, nothing to do.
#
# Environment: CEAC_DEBIAN_MIRROR (default http://deb.debian.org/debian),
# CEAC_DEBIAN_SECURITY (default http://deb.debian.org/debian-security), CEAC_DEBIAN_SUITE
# (default bookworm). Re-running re-uses the downloaded packages (SYSROOT/.apt/archives).
set -eu

SYSROOT=${1:-build-arm64-sysroot}
MIRROR=${CEAC_DEBIAN_MIRROR:-http://deb.debian.org/debian}
SECURITY=${CEAC_DEBIAN_SECURITY:-http://deb.debian.org/debian-security}
SUITE=${CEAC_DEBIAN_SUITE:-bookworm}
KEYRING=/usr/share/keyrings/debian-archive-keyring.gpg

# What the Pi's set links (CMakeLists.txt, common/, hw/, tests/ with CEAC_BUILD_EXPERIMENT=OFF),
# plus the C/C++ runtime that --sysroot takes from here rather than from the cross toolchain.
# apt adds the dependencies (libsqlite3-0, libtinyxml2, libfoonathan-memory, libfmt, ...).
PACKAGES="libc6-dev libstdc++-12-dev libgcc-12-dev
  libfastrtps-dev libfastcdr-dev libeigen3-dev libspdlog-dev libyaml-cpp-dev libcli11-dev
  nlohmann-json3-dev libssl-dev libgpiod-dev libsystemd-dev libgtest-dev libgmock-dev"

[ -r "$KEYRING" ] || { echo "make_arm64_sysroot: $KEYRING missing (debian-archive-keyring)" >&2; exit 1; }
mkdir -p "$SYSROOT"
SYSROOT=$(cd "$SYSROOT" && pwd)
APT_DIR=$SYSROOT/.apt
mkdir -p "$APT_DIR/lists/partial" "$APT_DIR/archives/partial" "$APT_DIR/sources.d" \
  "$APT_DIR/preferences.d"
: > "$APT_DIR/status"
cat > "$APT_DIR/sources.list" <<EOF
deb [arch=arm64 signed-by=$KEYRING] $MIRROR $SUITE main
deb [arch=arm64 signed-by=$KEYRING] $MIRROR $SUITE-updates main
deb [arch=arm64 signed-by=$KEYRING] $SECURITY $SUITE-security main
EOF

# The host's apt.conf.d is kept (proxies); everything else is private.
apt_private() {
  apt-get -q \
    -o APT::Architecture=arm64 -o APT::Architectures=arm64 \
    -o Dir::Etc::SourceList="$APT_DIR/sources.list" -o Dir::Etc::SourceParts="$APT_DIR/sources.d" \
    -o Dir::Etc::Preferences="$APT_DIR/preferences" \
    -o Dir::Etc::PreferencesParts="$APT_DIR/preferences.d" \
    -o Dir::State::Lists="$APT_DIR/lists" -o Dir::State::status="$APT_DIR/status" \
    -o Dir::Cache="$APT_DIR" -o Dir::Cache::archives="$APT_DIR/archives" \
    -o Dir::Cache::pkgcache="" -o Dir::Cache::srcpkgcache="" \
    -o Debug::NoLocking=1 -o APT::Install-Recommends=false -o APT::Install-Suggests=false \
    "$@"
}

echo "make_arm64_sysroot: resolving and downloading arm64 packages ($MIRROR $SUITE)"
apt_private update
# shellcheck disable=SC2086 # PACKAGES is a word list
apt_private install --download-only -y $PACKAGES

echo "make_arm64_sysroot: unpacking into $SYSROOT"
# Merged /usr, before unpacking, so that packages shipping /lib/... land in usr/lib.
mkdir -p "$SYSROOT/usr/lib" "$SYSROOT/usr/bin" "$SYSROOT/usr/sbin"
for d in lib bin sbin; do
  [ -e "$SYSROOT/$d" ] || ln -s "usr/$d" "$SYSROOT/$d"
done
n=0
for deb in "$APT_DIR"/archives/*.deb; do
  dpkg-deb -x "$deb" "$SYSROOT"
  n=$((n + 1))
done
echo "make_arm64_sysroot: $n packages unpacked"

# Absolute symlinks point into the build host; make them relative to the sysroot.
find "$SYSROOT/usr" -type l | while read -r link; do
  target=$(readlink "$link")
  case $target in
    /*)
      rel=$(realpath -m --relative-to="$(dirname "$link")" "$SYSROOT$target")
      ln -sfn "$rel" "$link"
      ;;
  esac
done

# Absolute /usr paths in CMake package configs: "/usr/..." and ";/usr/..." (lists) become
# "${CMAKE_SYSROOT}/usr/...". Comments and code that already use a variable are untouched.
for dir in "$SYSROOT/usr/lib/aarch64-linux-gnu/cmake" "$SYSROOT/usr/lib/cmake" \
  "$SYSROOT/usr/share/cmake"; do
  [ -d "$dir" ] || continue
  grep -rlE '["; ]/usr(/|")' "$dir" --include='*.cmake' | while read -r f; do
    sed -i -E 's#(["; ])/usr/#\1${CMAKE_SYSROOT}/usr/#g; s#"/usr"#"${CMAKE_SYSROOT}/usr"#g' "$f"
  done
done
# Debian's configs that resolve "/usr move" links compare REALPATHs: with the rewrite above both
# sides are inside the sysroot, so they agree.

# Fast DDS must be there, and its config.h where the cross compiler will look.
for f in usr/include/aarch64-linux-gnu/fastcdr/config.h usr/lib/aarch64-linux-gnu/libfastrtps.so \
  usr/lib/aarch64-linux-gnu/libsqlite3.so.0 usr/lib/aarch64-linux-gnu/cmake/fastrtps/fastrtps-config.cmake; do
  [ -e "$SYSROOT/$f" ] || { echo "make_arm64_sysroot: $f missing from the sysroot" >&2; exit 1; }
done
printf '%s\n' "$SUITE" "$(date -u +%FT%TZ)" > "$SYSROOT/.ceac-sysroot"
echo "make_arm64_sysroot: done: $SYSROOT ($(du -sh "$SYSROOT" --exclude=.apt | cut -f1))"
