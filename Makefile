# Thin front-end over CMake (as PX4 does). `make demo` and `make test` are the two set-up commands.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
CMAKE_BUILD_TYPE ?= RelWithDebInfo

# Debian 12 packages the project needs (build, tests, benchmarks, demo).
DEB_PACKAGES := build-essential cmake ccache pkg-config \
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools \
  libeigen3-dev libopencv-dev libspdlog-dev libyaml-cpp-dev libcli11-dev \
  libgtest-dev libgmock-dev libbenchmark-dev libboost-math-dev libsqlite3-dev libgpiod-dev libsystemd-dev \
  libplplot-dev plplot-driver-cairo nlohmann-json3-dev libssl-dev openssl python3

.PHONY: all deps build test demo demo-secure bench format clean packages

all: build

deps:
	@missing=$$(for p in $(DEB_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q "install ok installed" || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "make deps: installing missing Debian packages:" $$missing; \
	  SUDO=$$( [ "$$(id -u)" -eq 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	else echo "make deps: all Debian packages present"; fi

$(BUILD_DIR)/CMakeCache.txt:
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(CMAKE_BUILD_TYPE)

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
	# tests/analysis/reference_data.hpp is generated (make_reference.py): left as written.
	find common hw experiment services tests \( -name '*.cpp' -o -name '*.hpp' \) \
	  ! -name reference_data.hpp | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR)
