# Thin front-end over CMake (as PX4 does). `make demo` and `make test` are the two set-up commands.
BUILD_DIR ?= build
comma := ,
JOBS ?= $(shell nproc)
CMAKE_BUILD_TYPE ?= RelWithDebInfo

# Debian 12 packages the project needs (build, tests, benchmarks, demo).
DEB_PACKAGES := build-essential cmake ccache pkg-config \
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools \
  libeigen3-dev libopencv-dev libspdlog-dev libyaml-cpp-dev libcli11-dev \
  libgtest-dev libgmock-dev libbenchmark-dev libboost-math-dev libsqlite3-dev libgpiod-dev libsystemd-dev libsdl2-dev \
  libplplot-dev plplot-driver-cairo nlohmann-json3-dev libssl-dev openssl python3 libtinyxml2-dev \
  clang-format clang-tidy nftables
# Only for the arm64 cross-build (make pi-arm64): installed by that target, not by make test.
ARM64_PACKAGES := g++-aarch64-linux-gnu qemu-user-static

.PHONY: all deps build test demo demo-secure bench format format-check tidy asan tsan gates clean \
  packages pi-arm64 pi-arm64-test deps-arm64

# Project sources for clang-format / clang-tidy. tests/analysis/reference_data.hpp is generated
# (make_reference.py): left as written.
FORMAT_FILES = $(shell find common hw experiment services tests \( -name '*.cpp' -o -name '*.hpp' \) \
  ! -name reference_data.hpp | sort)
TIDY_DIR ?= build-tidy
# Top-level folders clang-tidy reads (a regex alternation).
TIDY_PATHS ?= common|hw|experiment|services|tests
ASAN_DIR ?= build-asan
TSAN_DIR ?= build-tsan
# OFF builds the Pi's set only (common/, hw/, tracker, controller and their tests): CI uses it to
# keep the sanitizer jobs within its time budget (.ci/run).
GATE_EXPERIMENT ?= ON
# `all` builds and runs every test under the sanitizer; `gate` only the tests labelled `gate`
# (unit tests of the libraries and the DDS suites: tests/CMakeLists.txt), which CI uses.
GATE_SET ?= all
# Extra ctest arguments for the sanitizer runs, e.g. GATE_CTEST_ARGS='-R test_loop'.
GATE_CTEST_ARGS ?=

all: build

# Installs the missing ones of the Debian packages $(1) (apt-get; sudo unless root).
define install_debs
	@missing=$$(for p in $(1); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q "install ok installed" || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "make deps: installing missing Debian packages:" $$missing; \
	  SUDO=$$( [ "$$(id -u)" -eq 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	else echo "make deps: all Debian packages present"; fi
endef

deps:
	$(call install_debs,$(DEB_PACKAGES))

deps-arm64: deps
	$(call install_debs,$(ARM64_PACKAGES))

$(BUILD_DIR)/CMakeCache.txt:
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(CMAKE_BUILD_TYPE) -DCEAC_WERROR=ON

build: deps $(BUILD_DIR)/CMakeCache.txt
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS) --timeout 300

demo: build
	./deploy/demo.sh $(BUILD_DIR)

# The same study with DDS-Security on every process (docs/security.md).
demo-secure: build
	./deploy/demo.sh --secure $(BUILD_DIR)

# Debian packages per host role (ceac-pi, ceac-laptop, ceac-doc) in $(BUILD_DIR)/packages.
packages: build
	cd $(BUILD_DIR) && cpack -G DEB -B packages

# The Pi's set cross-built for arm64 (docs/deployment.md, "Cross-building for the Pi"): a sysroot
# from Debian 12's arm64 packages (the host's packages are not touched), the toolchain file, and
# the unit tests under qemu-aarch64-static (`native-only`: DDS and process tests, see
# tests/CMakeLists.txt).
ARM64_DIR ?= build-arm64
ARM64_SYSROOT ?= $(CURDIR)/build-arm64-sysroot
# Empty: the whole Pi set. CI: `unit_gate_tests` (the unit tests of control, kinematics, util,
# tracker input, the elbow backends and the controller node; tests/CMakeLists.txt), then ctest
# runs the `gate` label only.
ARM64_TARGETS ?=

$(ARM64_SYSROOT)/.ceac-sysroot:
	./deploy/tools/make_arm64_sysroot.sh $(ARM64_SYSROOT)

pi-arm64: deps-arm64 $(ARM64_SYSROOT)/.ceac-sysroot
	cmake -S . -B $(ARM64_DIR) -DCMAKE_BUILD_TYPE=$(CMAKE_BUILD_TYPE) -DCEAC_WERROR=ON \
	  -DCMAKE_TOOLCHAIN_FILE=$(CURDIR)/cmake/aarch64-linux-gnu.cmake -DCEAC_ARM64_SYSROOT=$(ARM64_SYSROOT) \
	  -DCEAC_BUILD_EXPERIMENT=OFF -DCEAC_BUILD_BENCHMARKS=OFF
	cmake --build $(ARM64_DIR) -j $(JOBS) $(if $(ARM64_TARGETS),--target $(ARM64_TARGETS))

# Under the emulator (3-10x slower, its threads scheduled by a loaded host) tests with tight
# real-time budgets can miss them. Excluded: the controller watchdog test, whose premise is that
# the test thread calls iterate() again within the 20 ms watchdog (under qemu it often does not,
# so the watchdog trips twice; it passes natively). until-pass:3 for the RoboClaw's reply timing
# and the PWM open-loop estimate (timed over a real 100 ms sleep): a real failure fails all
# three runs.
ARM64_CTEST_EXCLUDE ?= TheWatchdogStopsAnElbowWhoseLoopIsStuckInADriverCall
pi-arm64-test: pi-arm64
	cd $(ARM64_DIR) && ctest --output-on-failure -j $(JOBS) --timeout 300 -LE native-only \
	  $(if $(ARM64_TARGETS),-L gate) -E '$(ARM64_CTEST_EXCLUDE)' --repeat until-pass:3

bench: build
	./deploy/bench.sh $(BUILD_DIR)

format:
	clang-format -i $(FORMAT_FILES)

# The gates (docs/quality.md). Each sanitizer has its own build directory; -Werror throughout.
format-check:
	clang-format --dry-run --Werror $(FORMAT_FILES)

# clang-tidy needs the compile commands and the generated IDL headers, not a build.
tidy: deps
	cmake -S . -B $(TIDY_DIR) -DCMAKE_BUILD_TYPE=$(CMAKE_BUILD_TYPE) > /dev/null
	cmake --build $(TIDY_DIR) --target ceac_msgs_sources
	run-clang-tidy -quiet -j $(JOBS) -p $(TIDY_DIR) '^$(CURDIR)/($(TIDY_PATHS))/'

# halt_on_error: the first finding fails the process, hence the test. The services started by the
# process-level tests inherit these options.
SAN_ENV := ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions=$(CURDIR)/.ci/lsan.supp:print_suppressions=0 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=$(CURDIR)/.ci/tsan.supp

define sanitizer_run
	cmake -S . -B $(1) -DCMAKE_BUILD_TYPE=$(CMAKE_BUILD_TYPE) -DCEAC_SANITIZE=$(2) -DCEAC_WERROR=ON \
	  -DCEAC_BUILD_BENCHMARKS=OFF -DCEAC_BUILD_EXPERIMENT=$(GATE_EXPERIMENT)
	cmake --build $(1) -j $(JOBS) $(if $(filter gate,$(GATE_SET)),--target gate_tests)
	cd $(1) && $(SAN_ENV) ctest --output-on-failure -j $(JOBS) --timeout 300 \
	  $(if $(filter gate,$(GATE_SET)),-L gate) $(GATE_CTEST_ARGS)
endef

asan: deps
	$(call sanitizer_run,$(ASAN_DIR),address$(comma)undefined)

tsan: deps
	$(call sanitizer_run,$(TSAN_DIR),thread)

gates: format-check tidy asan tsan

clean:
	rm -rf $(BUILD_DIR)
