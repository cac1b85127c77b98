#!/usr/bin/env bash
# Redraws the layer picture of docs/architecture.md from the build: build/layers.dot
# (written by CMake from the blocksim_layer calls of CMakeLists.txt) is copied to
# docs/layers.dot and rendered to docs/architecture.svg by Graphviz. The test
# Layers.ThePictureIsTheBuilds fails when docs/layers.dot is not the build's.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
[ -f "$build/layers.dot" ] || { echo "architecture: no $build/layers.dot (configure first: bash scripts/build.sh)" >&2; exit 1; }
cp "$build/layers.dot" docs/layers.dot
dot -Tsvg docs/layers.dot -o docs/architecture.svg
echo "architecture: docs/layers.dot and docs/architecture.svg redrawn"
