#!/usr/bin/env bash
# The main job: set up, build, and run the paper's figure-5 diagram (NMPC + high-gain
# observer + estimator 49) with its plots, then figure 5's overlay of no compensation,
# estimator (45) and estimator (49). Results go to results/. It installs and builds only
# what it runs (the program, not the tests: scripts/run_tests.sh adds those).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh main
bash scripts/build.sh main
./build/blocksim run diagrams/fig5_nmpc_estimator49.json --out results/fig5_nmpc_estimator49 --format csv,hdf5 --plot
./build/blocksim run diagrams/fig5_nmpc_estimator45.json --out results/fig5_nmpc_estimator45 --quiet
./build/blocksim run diagrams/fig2_nmpc_no_compensation.json --out results/fig2_nmpc_no_compensation --quiet
./build/blocksim plot results/fig2_nmpc_no_compensation results/fig5_nmpc_estimator45 \
    results/fig5_nmpc_estimator49 --labels "(none)" "(45)" "(49)" --out results/fig5_overlay
echo "main job: signals (CSV, HDF5), stats and plots in results/fig5_nmpc_estimator49, overlay in results/fig5_overlay"
