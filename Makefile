# verbd — the two commands of the README, and a few more.
#   make run    install what is missing, build, and run verbd
#   make test   install what is missing, build, and run the whole test suite
#   make bench  build and run the benchmarks (tests/bench/)
BUILD ?= build
JOBS ?= 2
DATA ?= ../shared/data
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: deps configure build run test bench clean

deps:
	bash deploy/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS) -DVERBD_SHARED_DATA=$(abspath $(DATA))

build: configure
	cmake --build $(BUILD) -j $(JOBS)

run: build
	@if [ -d "$(DATA)/kerr/ww3d" ]; then \
	  echo "verbd classify-cv on $(DATA)/kerr/ww3d"; \
	  $(BUILD)/server/verbd classify-cv --data $(DATA)/kerr/ww3d; \
	else \
	  echo "$(DATA)/kerr/ww3d not found: running on a generated data set"; \
	  $(BUILD)/server/verbd classify-cv --data generated; \
	fi

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

bench: build
	@for b in $(BUILD)/tests/bench/bench_*; do echo "== $$b"; $$b --benchmark_min_time=0.5 || exit 1; done

clean:
	rm -rf $(BUILD)
