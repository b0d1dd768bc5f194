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
  libplplot-dev plplot-driver-cairo nlohmann-json3-dev libssl-dev openssl python3 \
  clang-format clang-tidy

.PHONY: all deps build test demo demo-secure bench format format-check tidy asan tsan gates clean \
  packages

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
# Extra ctest arguments for the sanitizer runs, e.g. GATE_CTEST_ARGS='-R test_loop'.
GATE_CTEST_ARGS ?=

all: build

deps:
	@missing=$$(for p in $(DEB_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q "install ok installed" || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "make deps: installing missing Debian packages:" $$missing; \
	  SUDO=$$( [ "$$(id -u)" -eq 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	else echo "make deps: all Debian packages present"; fi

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
	cmake --build $(1) -j $(JOBS)
	cd $(1) && $(SAN_ENV) ctest --output-on-failure -j $(JOBS) --timeout 300 $(GATE_CTEST_ARGS)
endef

asan: deps
	$(call sanitizer_run,$(ASAN_DIR),address$(comma)undefined)

tsan: deps
	$(call sanitizer_run,$(TSAN_DIR),thread)

gates: format-check tidy asan tsan

clean:
	rm -rf $(BUILD_DIR)
