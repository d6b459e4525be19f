# Luisa — the two commands a new user runs: `make render` and `make test`.
#
#   make build     bootstrap (install missing Debian packages), configure, build
#   make test      build, then run every test (lit suites and unit tests) with ctest
#   make render    build and render the bundled Cornell box scene file
#                  (renderer/scenes/cornell-box.xml) to $(BUILD_DIR)/cornell-box.png
#                  and .exr (RENDER_FLAGS: more luisa-render options, e.g.
#                  --spp 256 --device vulkan, or SCENE=path/to/scene.xml)
#   make fuzz      run the IR parser and scene-file fuzzers for FUZZ_SECONDS each
#   make docs      regenerate docs/generated/ from the ODS descriptions
#
# Variables: BUILD_DIR (build), BUILD_TYPE (Release), CXX / CC (clang++-19 /
# clang-19; g++-12 also works), JOBS (all cores).

BUILD_DIR ?= build
BUILD_TYPE ?= Release
CXX_COMPILER ?= clang++-19
C_COMPILER ?= clang-19
JOBS ?= $(shell nproc)
FUZZ_SECONDS ?= 60
FUZZ_BUILD_DIR ?= build-fuzz
RENDER_FLAGS ?=
SCENE ?= renderer/scenes/cornell-box.xml

# ccache keyed on paths relative to the checkout (base_dir, no working
# directory in the hash), so that a clone elsewhere (CI's clean clone) reuses
# the objects of earlier builds instead of compiling everything again.
# (ccache 4.7 has no KEY=VALUE arguments, hence env.)
CCACHE_LAUNCHER = env;CCACHE_BASEDIR=$(CURDIR);CCACHE_NOHASHDIR=true;ccache

CMAKE_FLAGS = -G Ninja \
  -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) \
  -DCMAKE_CXX_COMPILER=$(CXX_COMPILER) \
  -DCMAKE_C_COMPILER=$(C_COMPILER) \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$(CCACHE_LAUNCHER)" \
  -DCMAKE_C_COMPILER_LAUNCHER="$(CCACHE_LAUNCHER)"

.PHONY: all bootstrap configure build test render fuzz docs clean

all: build

bootstrap:
	@scripts/bootstrap.sh

configure: bootstrap
	@if [ ! -f $(BUILD_DIR)/build.ninja ]; then \
	  cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS); \
	fi

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

render: build
	$(BUILD_DIR)/bin/luisa-render $(SCENE) $(RENDER_FLAGS) \
	  --output $(BUILD_DIR)/$(basename $(notdir $(SCENE))).exr \
	  --output $(BUILD_DIR)/$(basename $(notdir $(SCENE))).png

fuzz: bootstrap
	@scripts/fuzz.sh $(FUZZ_BUILD_DIR) $(FUZZ_SECONDS)

docs: build
	cmake --build $(BUILD_DIR) --target LuisaIRDocGen
	mkdir -p docs/generated
	cp $(BUILD_DIR)/ir/include/luisa/ir/LuisaOps.md docs/generated/ops.md
	cp $(BUILD_DIR)/ir/include/luisa/ir/LuisaTypes.md docs/generated/types.md
	cp $(BUILD_DIR)/ir/include/luisa/ir/LuisaAttributes.md docs/generated/attributes.md

clean:
	rm -rf $(BUILD_DIR) $(FUZZ_BUILD_DIR)
