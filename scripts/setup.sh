#!/usr/bin/env bash
# Installs the Debian 12 packages blocksim builds with (skips apt when all are present), then
# builds SUNDIALS with optimisation from Debian's source package (scripts/build_sundials.sh;
# cached, so a second run reuses it).
#
#   setup.sh         everything the test suite needs (GoogleTest, Python, Slurm, ...)
#   setup.sh main    only what the blocksim program needs to build and to plot
#   setup.sh fuzz    everything, and the libFuzzer target's clang
#   setup.sh lint    everything, and clang-format and clang-tidy (scripts/lint.sh)
set -euo pipefail
# What `blocksim` itself builds with and runs (the main job: scripts/main_job.sh).
PACKAGES=(build-essential cmake dpkg-dev libeigen3-dev libsundials-dev nlohmann-json3-dev libcli11-dev
          libhdf5-dev libmatio-dev pkg-config libssl-dev libmuparser-dev libsuitesparse-dev liburdfdom-dev
          liborocos-kdl-dev gnuplot-nox graphviz)  # gnuplot: the plots; graphviz: diagram.svg
if [ "${1:-}" != "main" ]; then
  # The tests, benchmarks, Python package and documentation checks.
  PACKAGES+=(libgtest-dev libgmock-dev libbenchmark-dev python3-jsonschema
             python3-h5py python3-scipy python3-numpy python3-dev pybind11-dev python3-pytest python3-pandas
             python3-matplotlib python3-nbclient python3-nbformat python3-ipykernel
             slurm-wlm munge)  # the Slurm test starts its own single-node cluster
fi
[ "${1:-}" = "fuzz" ] && PACKAGES+=(clang-14 libfuzzer-14-dev libclang-rt-14-dev)
[ "${1:-}" = "lint" ] && PACKAGES+=(clang-format clang-tidy)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
here="$(dirname "$0")"
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all packages present"
  bash "$here/build_sundials.sh"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "setup: installing ${missing[*]}"
# Installing slurm-wlm and munge must not start their system services (the test starts
# daemons of its own, with its own configuration): a policy-rc.d that refuses every start,
# for the time of the install, unless the machine has one already.
guard=""
if [ ! -e /usr/sbin/policy-rc.d ]; then
  printf '#!/bin/sh\nexit 101\n' | $SUDO tee /usr/sbin/policy-rc.d >/dev/null
  $SUDO chmod +x /usr/sbin/policy-rc.d
  guard=1
fi
trap '[ -n "$guard" ] && $SUDO rm -f /usr/sbin/policy-rc.d' EXIT
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
bash "$here/build_sundials.sh"
