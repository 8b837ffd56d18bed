# Kestrel: a thin wrapper over CMake. `make demo` and `make test` are the two commands.
# Each installs the Debian packages it needs when they are missing (as root, as CI runs).

DEBIAN_PACKAGES := g++ cmake make pkg-config libeigen3-dev libfcl-dev \
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev \
  coinor-libipopt-dev libsundials-dev libbenchmark-dev libgtest-dev \
  libnanoflann-dev libyaml-cpp-dev libcli11-dev libembree-dev libassimp-dev zlib1g-dev \
  libgoogle-perftools-dev \
  liblzma-dev libpng-dev nlohmann-json3-dev clang-format rt-tests \
  libroscpp-dev librosbag-storage-dev libstd-msgs-dev libsensor-msgs-dev libnav-msgs-dev \
  libgeometry-msgs-dev libvisualization-msgs-dev ros-std-msgs ros-geometry-msgs python3-gencpp \
  python3-genmsg python3-rosmaster python3-rosbag python3-rostopic python3-rospy \
  python3-std-msgs python3-geometry-msgs python3-sensor-msgs python3-nav-msgs \
  python3-visualization-msgs
# Only `make fuzz` needs these (libFuzzer, ASan and UBSan runtimes for clang 14).
FUZZ_PACKAGES := clang-14 libclang-rt-14-dev

BUILD      ?= build
BUILD_TSAN ?= build-tsan
BENCH_OUT  ?= bench/out
JOBS       ?= $(shell nproc)
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

NODE_DIR := tests/node

.PHONY: all deps fuzz-deps node-deps build test test-tsan demo bench fuzz format clean

all: build

# Installs only what is missing; a no-op on a machine that has everything.
deps:
	@missing=$$(for p in $(DEBIAN_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "kestrel: installing Debian packages: $$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends $$missing; \
	fi

fuzz-deps:
	@$(MAKE) --no-print-directory deps DEBIAN_PACKAGES="$(DEBIAN_PACKAGES) $(FUZZ_PACKAGES)"

# The npm packages the tests compare against (node-mavlink, @foxglove/ulog, @mcap/core),
# pinned by tests/node/package-lock.json; npm ci runs again only when the lock file changes.
node-deps:
	@command -v npm >/dev/null 2>&1 || { SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends nodejs npm; }
	@if [ ! -f $(NODE_DIR)/node_modules/.package-lock.json ] || [ $(NODE_DIR)/package-lock.json -nt $(NODE_DIR)/node_modules/.package-lock.json ]; then \
	  echo "kestrel: installing the test's npm packages (npm ci in $(NODE_DIR))"; \
	  cd $(NODE_DIR) && npm ci --no-audit --no-fund --loglevel=error; \
	fi

build: deps node-deps
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j $(JOBS)

# Concurrency tests again under ThreadSanitizer: a data race fails the run. The executive's
# concurrency units, the logger's writer thread and a short whole flight on 2 workers
# (ctest -L tsan). -O1 -g1 (line tables, no variables) halves the compile time of -O2 -g
# and keeps file:line in every report.
test-tsan: deps
	cmake -S . -B $(BUILD_TSAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKESTREL_SANITIZE=thread -DKESTREL_TSAN_ONLY=ON \
	  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
	cmake --build $(BUILD_TSAN) -j $(JOBS) --target kestrel_tsan_tests
	cd $(BUILD_TSAN) && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" ctest --output-on-failure -L tsan

test: build test-tsan
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

demo: build
	./tools/demo.sh $(BUILD)

# Every suite's Google Benchmark JSON + budget.json, with machine, load, compiler, build
# type and commit, into BENCH_OUT; tools/bench_compare.py OLD NEW compares two such folders.
bench: deps
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS) -DKESTREL_BENCHMARKS=ON
	cmake --build $(BUILD) -j $(JOBS)
	./tools/bench.sh $(BUILD) $(BENCH_OUT)

# libFuzzer targets for every reader (tests/fuzz, docs/fuzzing.md), ASan + UBSan, each
# run to 10 M executions or 1 hour (FUZZ_RUNS, FUZZ_SECONDS); `make test` replays their
# corpora and crash reproducers as ctests (label fuzz).
fuzz: fuzz-deps
	./tools/fuzz.sh

# Applies .clang-format to every C++ file (the `format` ctest fails on one it would change).
format: deps
	./tools/format.sh

clean:
	rm -rf $(BUILD) $(BUILD_TSAN) build-fuzz
