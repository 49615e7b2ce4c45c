# Front door. `make demo` and `make test` each install what is missing and build first.
.PHONY: all deps build demo test test-asan bench install clean

AIMPATH := build/release/apps/aimpath/aimpath
OUT ?= out/demo
SIM_OUT ?= out/sim

all: build

deps:
	@scripts/install-deps

build: deps
	@test -f build/release/build.ninja || cmake --preset release
	cmake --build --preset release

# The built-in scene's files (the README's commands run in $(OUT)), then the rehearsal of
# the default scenario on the simulated vehicle and arm: its metrics, and where its pictures are.
demo: build
	@$(AIMPATH) demo --out $(OUT) > /dev/null
	@echo "aimpath demo: the built-in scene's scans, meshes and paths in $(OUT)/"
	$(AIMPATH) sim --out $(SIM_OUT)

test: build
	ctest --preset release

test-asan: deps
	@test -f build/asan/build.ninja || cmake --preset asan
	cmake --build --preset asan
	ctest --preset asan

bench: build
	@scripts/install-deps --bench
	cmake -S . -B build/release -DAIMPATH_BUILD_BENCH=ON
	cmake --build --preset release
	scripts/run-bench
	scripts/bench-peers

install: build
	cmake --install build/release --prefix $(or $(PREFIX),/usr/local)

clean:
	rm -rf build out
