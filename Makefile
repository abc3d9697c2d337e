# The two set-up commands of a fresh Debian 12 machine:
#   make demo   installs what is missing, builds, and runs the main job on the bundled sample
#   make test   installs what is missing, builds, and runs every test
PACKAGES := cmake make g++ clang libclang-rt-14-dev libfmt-dev libcli11-dev nlohmann-json3-dev \
            libgtest-dev libgmock-dev libbenchmark-dev zlib1g-dev libglm-dev libstb-dev libtinygltf-dev \
            libosmesa6-dev
JOBS ?= $(shell nproc)
BUILD := build/release
M4FACE := $(BUILD)/apps/m4face/m4face

.PHONY: demo test deps build asan-test fuzz clean

deps:
	@missing=""; \
	for p in $(PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "m4face: installing$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	  else \
	    echo "m4face: missing Debian packages. Run:"; \
	    echo "  sudo apt-get install -y$$missing"; \
	    exit 1; \
	  fi; \
	fi

build: deps
	cmake --preset release
	cmake --build --preset release -j $(JOBS)

demo: build
	$(M4FACE) info $(BUILD)/samples/face_demo.mp4
	$(M4FACE) scene $(BUILD)/samples/face_demo.mp4
	$(M4FACE) fap decode $(BUILD)/samples/face_demo.mp4 -o $(BUILD)/samples/face_demo.fap
	$(M4FACE) render $(BUILD)/samples/face_demo.mp4 -o out/demo --size 640x480
	@echo "The sample's frames are in out/demo/ (frame_000000.png ...)"

test: build
	ctest --preset release -j $(JOBS)

asan-test: deps
	cmake --preset sanitize
	cmake --build --preset sanitize -j $(JOBS)
	ctest --preset sanitize -j $(JOBS)

fuzz: deps
	cmake --preset sanitize
	cmake --build --preset fuzz -j $(JOBS)

clean:
	rm -rf build
