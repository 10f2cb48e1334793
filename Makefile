# povstream: the two commands of the README.
#   make demo   installs missing packages, builds, streams the canal case from 4 MPI ranks, renders, makes a movie
#   make demo-porous   the same with the porous medium (CellField of the solid cells, velocity plane)
#   make demo-sphere   a sphere moving through the fluid, drawn with its track and force (Listing 3)
#   make demo-dam      the breaking dam: free-surface LBM, the water's surface meshed and rendered with photons
#   make gallery   the README's pictures: one frame of each demo at 1280x720, antialiased, with area lights,
#                  timed; docs/images/gallery/ and README's gallery block (deploy/run-gallery.sh)
#   make test   installs missing packages, builds, runs every test
#   make report   measures speed against error and how cost grows, writes docs/report/*.json, the plots,
#                 docs/REPORT.md and every generated block of the docs (ONLY="mesh cells": some measures;
#                 QUICK=1: under 10 minutes, into docs/report/quick/ and build/report-quick/; bench/report/report.py)
#   make soak   the load test: 16 ranks x 1000 frames through one server (RANKS, FRAMES; bench/soak/soak.sh)
#   make walberla WALBERLA_SOURCE=<dir>        three waLBerla apps with povstream (clients/walberla), against
#                                              the waLBerla source tree <dir> (a mirror of it in build/walberla)
#   make test-walberla WALBERLA_SOURCE=<dir>   builds them and runs their tests (real waLBerla runs against
#                                              waLBerla's own VTK output)
#   make fuzz   builds the libFuzzer targets with clang (build-fuzz/) and runs each FUZZ_SECONDS (default 60);
#               new corpus entries and crash files go to build-fuzz/work (FUZZ_MERGE=1: merged into fuzz/corpus)
BUILD ?= build
JOBS  ?= $(shell nproc)
FUZZ_SECONDS ?= 60

.PHONY: all deps configure build demo demo-porous demo-sphere demo-dam gallery test walberla test-walberla fuzz bench report soak clean format

all: build

deps:
	@./deploy/install-deps.sh

configure: deps
	@mkdir -p $(BUILD) && cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release > $(BUILD)/configure.log 2>&1 || { cat $(BUILD)/configure.log; exit 1; }

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	@./deploy/run-demo.sh

demo-porous: build
	@./deploy/run-demo-porous.sh

demo-sphere: build
	@./deploy/run-demo-sphere.sh
demo-dam: build
	@./deploy/run-demo-dam.sh

gallery: build
	@./deploy/run-gallery.sh

test: build
	@cd $(BUILD) && WALBERLA_SOURCE="$(WALBERLA_SOURCE)" ctest --output-on-failure -j 2 --timeout 600

walberla: build
	@BUILD=$(BUILD) JOBS=$(JOBS) WALBERLA_SOURCE="$(WALBERLA_SOURCE)" ./clients/walberla/build.sh

test-walberla: walberla
	@cd $(BUILD)/walberla/build && ctest --output-on-failure --timeout 600

fuzz: deps
	@JOBS=$(JOBS) FUZZ_SECONDS=$(FUZZ_SECONDS) ./fuzz/run.sh --build build-fuzz

bench: build
	@./bench/run-benchmarks.sh

report:
	@POVSTREAM_WITH_VTK=1 ./deploy/install-deps.sh
	@$(MAKE) --no-print-directory build
	@BUILD=$(BUILD) WALBERLA_SOURCE="$(WALBERLA_SOURCE)" /usr/bin/python3 bench/report/report.py run $(if $(QUICK),--quick) $(if $(ONLY),--only "$(ONLY)")

soak: build
	@./bench/soak/soak.sh $(BUILD)

format:
	@git ls-files '*.cpp' '*.hpp' '*.h' '*.c' | xargs clang-format -i

clean:
	@rm -rf $(BUILD)
