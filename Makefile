# EyeLevel entry points. The two a new machine needs:
#   make demo   set up, build, and adapt the shipped example panorama to two eye heights
#   make test   set up, build, and run every test
BUILD ?= build
BUILD_TYPE ?= RelWithDebInfo
JOBS ?= 2
EYELEVEL := $(BUILD)/src/eyelevel/tools/eyelevel
EXAMPLE := examples/room
DEMO_OUT := out/demo

.PHONY: setup configure build viewer demo test test-web sanitize fuzz bench format example bench-eval \
        clean

setup:
	bash scripts/setup-deps.sh

configure: setup
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)

build: configure
	cmake --build $(BUILD) -j$(JOBS)

# The web / VR viewer (web/dist), served by `eyelevel serve`.
viewer: setup
	cd web && npm run build

demo: build viewer
	mkdir -p $(DEMO_OUT)
	@echo "== adapt the 1.40 m capture to a 1.65 m and a 1.15 m eye (LDI, learned inpainting)"
	$(EYELEVEL) adapt $(EXAMPLE)/capture_1.40m.png --depth $(EXAMPLE)/capture_1.40m_depth.exr \
	  --labels $(EXAMPLE)/capture_1.40m_labels.png \
	  --capture-height-m 1.40 --eye-height-m 1.65 -o $(DEMO_OUT)/adapted_1.65m.png \
	  --hole-mask-out $(DEMO_OUT)/holes_1.65m.png --perspective 0,-15,90,1280x960
	$(EYELEVEL) adapt $(EXAMPLE)/capture_1.40m.png --depth $(EXAMPLE)/capture_1.40m_depth.exr \
	  --labels $(EXAMPLE)/capture_1.40m_labels.png \
	  --capture-height-m 1.40 --eye-height-m 1.15 -o $(DEMO_OUT)/adapted_1.15m.png \
	  --hole-mask-out $(DEMO_OUT)/holes_1.15m.png --perspective 0,-15,90,1280x960
	@echo "== unadapted capture vs the true 1.65 m view"
	$(EYELEVEL) compare $(EXAMPLE)/capture_1.40m.png $(EXAMPLE)/truth_1.65m.png
	@echo "== adapted vs the true 1.65 m view"
	$(EYELEVEL) compare $(DEMO_OUT)/adapted_1.65m.png $(EXAMPLE)/truth_1.65m.png
	@echo "== unadapted capture vs the true 1.15 m view"
	$(EYELEVEL) compare $(EXAMPLE)/capture_1.40m.png $(EXAMPLE)/truth_1.15m.png
	@echo "== adapted vs the true 1.15 m view"
	$(EYELEVEL) compare $(DEMO_OUT)/adapted_1.15m.png $(EXAMPLE)/truth_1.15m.png
	@echo "== build the LDI once, render the paper's 141-190 cm eye heights from it"
	$(EYELEVEL) ldi build $(EXAMPLE)/capture_1.40m.png --depth $(EXAMPLE)/capture_1.40m_depth.exr \
	  --labels $(EXAMPLE)/capture_1.40m_labels.png --capture-height-m 1.40 -o $(DEMO_OUT)/room.ldi
	$(EYELEVEL) ldi render $(DEMO_OUT)/room.ldi --sweep 1.41:1.90:0.01 -o $(DEMO_OUT)/sweep
	@echo "== export the LDI for the web / VR viewer (see it with: $(EYELEVEL) serve $(DEMO_OUT)/scenes)"
	mkdir -p $(DEMO_OUT)/scenes
	$(EYELEVEL) export $(DEMO_OUT)/room.ldi -o $(DEMO_OUT)/scenes/room.glb
	@echo "== the panorama alone: depth and labels from the network, scaled by the floor (1.30 m)"
	$(EYELEVEL) adapt examples/synth_room/rgb.png --capture-height-m 1.30 --eye-height-m 1.55 \
	  -o $(DEMO_OUT)/synth_room_1.55m.png --estimated-depth-out $(DEMO_OUT)/synth_room_depth.exr \
	  --labels-out $(DEMO_OUT)/synth_room_labels.png
	@echo "Outputs are in $(DEMO_OUT)/"

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)
	$(MAKE) test-web

# The viewer's tests in a real browser (Debian's chromium, headless) against the built binary.
test-web: build viewer
	cd web && EYELEVEL_BIN=$(abspath $(EYELEVEL)) npm test

# The whole suite under AddressSanitizer + UndefinedBehaviorSanitizer, in its own build folder.
# The longest tests (whole photoreal scenes, the reduced bench end to end, the floor fit over
# held-out scenes) take minutes each at -O1 under ASan; `make test` runs them unsanitized, and
# the code they drive is covered under the sanitizers by the smaller tests of the same modules.
SANITIZE_EXCLUDE ?= HomeFamiliesTest|CliTest.ReducedBenchSetSynthesizesAndEvaluates|DepthEstimatorTest.FloorFitOfUnscaledDepthFindsTheCameraHeightOnHeldOutScenes
sanitize: setup
	cmake -S . -B $(BUILD)-sanitize -DCMAKE_BUILD_TYPE=Debug -DEYELEVEL_SANITIZE=ON \
	  -DEYELEVEL_BUILD_BENCHMARKS=OFF
	cmake --build $(BUILD)-sanitize -j$(JOBS)
	cd $(BUILD)-sanitize && ctest --output-on-failure -j$(JOBS) -E '$(SANITIZE_EXCLUDE)'

# libFuzzer targets (fuzz/, see fuzz/README.md): built with clang, ASan + UBSan, in their own build
# folder (only the fuzz targets and the libraries they read with), then each run for FUZZ_SECONDS
# seconds from its committed seeds; fails on any crash, leak, hang or sanitizer report.
FUZZ_BUILD ?= $(BUILD)-fuzz
FUZZ_SECONDS ?= 20
fuzz: setup
	cmake -S . -B $(FUZZ_BUILD) -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DEYELEVEL_FUZZ=ON -DEYELEVEL_BUILD_TESTS=OFF -DEYELEVEL_BUILD_BENCHMARKS=OFF
	cmake --build $(FUZZ_BUILD) -j$(JOBS) --target eyelevel_fuzzers
	bash fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

bench: build
	$(BUILD)/bench/eyelevel_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

format:
	clang-format -i $$(git ls-files '*.cc' '*.h')

# The synthetic evaluation set (10 scenes per family, fixed seeds) and the Table-1 report of the
# issue: identity and parallax at -0.25 and +0.25 m with ground-truth depth.
bench-eval: build
	$(EYELEVEL) synth --preset bench -o out/bench/data
	$(EYELEVEL) eval out/bench/data --shift-m -0.25,0.25 --methods identity,parallax --depth gt \
	  -o out/bench/report
	@echo "Report: out/bench/report/report.md"

# Regenerates the shipped example scene (deterministic: the same bytes every time).
example: build
	$(BUILD)/examples/make_room_example $(EXAMPLE)

clean:
	rm -rf $(BUILD) $(BUILD)-sanitize $(FUZZ_BUILD) out
