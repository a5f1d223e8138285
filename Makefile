# The front door. Each target installs what is missing (scripts/install-deps), configures with a
# CMake preset, builds and runs. JOBS defaults to the number of cores.
JOBS ?= $(shell nproc)
GAPLESS := build/host/host_sim/gapless
# ccache (the presets use it as compiler launcher): hash paths relative to the checkout so that
# another clone of the same tree hits the same cache.
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := true

.PHONY: all deps build demo test asan-test rpi rpi-test fuzz format check-format bench clean

all: build

deps:
	scripts/install-deps

build: deps
	cmake --preset host
	cmake --build --preset host -j $(JOBS)

demo: build
	$(GAPLESS) demo

test: build
	ctest --preset host -j $(JOBS)

asan-test: deps
	cmake --preset host-asan
	cmake --build --preset host-asan -j $(JOBS)
	ctest --preset host-asan -j $(JOBS)

rpi:
	scripts/install-deps --cross
	cmake --preset rpi-aarch64
	cmake --build --preset rpi-aarch64 -j $(JOBS)
	file build/rpi-aarch64/firmware/gaplessd

rpi-test: rpi
	ctest --preset rpi-aarch64 -j $(JOBS)

fuzz: deps
	cmake --preset fuzz
	cmake --build --preset fuzz -j $(JOBS)

bench: build
	@for b in $$(find build/host/bench -maxdepth 2 -type f -executable -name 'bench_*'); do echo "== $$b"; $$b; done

format:
	scripts/check-format --fix

check-format:
	scripts/check-format

clean:
	rm -rf build
