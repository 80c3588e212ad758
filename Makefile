# verbd — the two commands of the README, and a few more.
#   make run    install what is missing, build, and run verbd
#   make test   install what is missing, build, and run the whole test suite
#   make bench  build and run the benchmarks (tests/bench/)
#   make bench-http  load the daemon with wrk (tests/bench/bench_http.sh)
#   make asan   the whole test suite under ASan+UBSan (clang, build-asan/)
#   make tsan   the threaded tests (integration, storage, api, sim, jobs) under TSan (clang, build-tsan/)
#   make fuzz   every libFuzzer harness for FUZZ_SECONDS each (clang, build-fuzz/)
BUILD ?= build
JOBS ?= 2
DATA ?= ../shared/data
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: deps configure build run test bench bench-http clean asan tsan

deps:
	bash deploy/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS) -DVERBD_SHARED_DATA=$(abspath $(DATA))

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# The daemon on its embedded defaults: 127.0.0.1:8080, database ./verbd.db.
# It prints where it listens; Ctrl-C (SIGINT) or SIGTERM stops it cleanly.
run: build
	@echo "starting verbd serve (defaults: --listen 127.0.0.1:8080 --db ./verbd.db); Ctrl-C stops it"
	$(BUILD)/server/verbd serve

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

bench: build
	@for b in $(BUILD)/tests/bench/bench_*; do echo "== $$b"; $$b --benchmark_min_time=0.5 || exit 1; done

# HTTP load of the daemon with wrk: classify, uploads, idle memory.
bench-http: build
	bash tests/bench/bench_http.sh $(BUILD) $(DATA) 10

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(TSAN_BUILD) $(FUZZ_BUILD)

# Sanitizer builds: clang, one folder each, benchmarks off (timings under a
# sanitizer mean nothing). -O1 keeps the suite fast enough for CI; line tables
# are enough for symbolised stacks. Reports fail the run (tests/sanitizers/run.sh).
ASAN_BUILD ?= build-asan
TSAN_BUILD ?= build-tsan
SAN_CMAKE = -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -fno-omit-frame-pointer" \
	-DVERBD_BENCH=OFF -DVERBD_WERROR=OFF -DVERBD_SHARED_DATA=$(abspath $(DATA)) \
	$(if $(shell command -v ccache),-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
ASAN_FLAGS = -fsanitize=address,undefined -fno-sanitize-recover=all
TSAN_FLAGS = -fsanitize=thread
TSAN_TARGETS = verbd integration_test storage_test api_test sim_test jobs_test
TSAN_LABELS = integration|storage|api|sim|jobs

asan:
	bash deploy/install-deps.sh clang
	cmake -S . -B $(ASAN_BUILD) $(SAN_CMAKE) -DCMAKE_CXX_FLAGS="$(ASAN_FLAGS)" \
		-DCMAKE_EXE_LINKER_FLAGS="$(ASAN_FLAGS)"
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	bash tests/sanitizers/run.sh asan $(ASAN_BUILD) -j $(JOBS)

tsan:
	bash deploy/install-deps.sh clang
	cmake -S . -B $(TSAN_BUILD) $(SAN_CMAKE) -DCMAKE_CXX_FLAGS="$(TSAN_FLAGS)" \
		-DCMAKE_EXE_LINKER_FLAGS="$(TSAN_FLAGS)"
	cmake --build $(TSAN_BUILD) -j $(JOBS) --target $(TSAN_TARGETS)
	bash tests/sanitizers/run.sh tsan $(TSAN_BUILD) -j $(JOBS) -L '$(TSAN_LABELS)'

# libFuzzer harnesses (tests/fuzz/): clang, every library built with
# ASan+UBSan and coverage, in $(FUZZ_BUILD)/; each harness runs FUZZ_SECONDS
# with -rss_limit_mb=2048 -timeout=10, FUZZ_JOBS at a time; crash inputs go to
# $(FUZZ_BUILD)/artifacts/. Fails on any crash, leak, OOM or timeout.
#   make fuzz [FUZZ_SECONDS=600] [FUZZ_JOBS=1] [FUZZ_HARNESSES="lisp http"]
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 600
FUZZ_JOBS ?= 1
FUZZ_HARNESSES ?=
.PHONY: fuzz
fuzz:
	bash deploy/install-deps.sh clang
	cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ -DVERBD_FUZZ=ON \
		-DVERBD_TESTS=OFF -DVERBD_BENCH=OFF -DVERBD_WERROR=OFF \
		$(if $(shell command -v ccache),-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzzers
	FUZZ_JOBS=$(FUZZ_JOBS) bash tests/fuzz/run_fuzz.sh $(FUZZ_BUILD) $(FUZZ_SECONDS) $(FUZZ_HARNESSES)
