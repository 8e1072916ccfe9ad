#!/usr/bin/env bash
# The build stage of docker/Dockerfile, as a script so that CI (which has no Docker engine) runs
# the very same steps: configure a portable Release build without tests or benchmarks, build,
# and install into PREFIX (default /opt/scalestudy): bin/scalestudy, share/scalestudy/web,
# share/scalestudy/study_protocols.
# Usage: docker/build-steps.sh [PREFIX] [BUILD_DIR]
# SCALESTUDY_DOCKER_BUILD_TYPE replaces the image's Release (docker/check uses an unoptimized
# build: the same steps and files, compiled without optimization).
set -euo pipefail
cd "$(dirname "$0")/.."
prefix=${1:-/opt/scalestudy}
build=${2:-build-docker}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE="${SCALESTUDY_DOCKER_BUILD_TYPE:-Release}" \
  -DSCALESTUDY_PORTABLE=ON \
  -DSCALESTUDY_BUILD_TESTS=OFF -DSCALESTUDY_BUILD_BENCHMARKS=OFF -DCMAKE_INSTALL_PREFIX="$prefix"
cmake --build "$build" --target scalestudy
cmake --install "$build"
"$prefix/bin/scalestudy" --help >/dev/null
