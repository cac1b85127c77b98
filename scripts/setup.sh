#!/usr/bin/env bash
# Installs the Debian 12 packages blocksim builds with (skips apt when all are present), then
# builds SUNDIALS with optimisation from Debian's source package (scripts/build_sundials.sh;
# cached, so a second run reuses it).
set -euo pipefail
PACKAGES=(build-essential cmake dpkg-dev libeigen3-dev libsundials-dev nlohmann-json3-dev
          libgtest-dev libgmock-dev libcli11-dev libbenchmark-dev gnuplot-nox graphviz python3-jsonschema
          libhdf5-dev libmatio-dev pkg-config libssl-dev python3-h5py python3-scipy python3-numpy
          python3-dev pybind11-dev python3-pytest python3-pandas python3-matplotlib python3-nbclient
          python3-nbformat python3-ipykernel
          libmuparser-dev libsuitesparse-dev liburdfdom-dev liborocos-kdl-dev slurm-wlm munge)  # the Slurm test starts its own single-node cluster
# `setup.sh fuzz` adds what the libFuzzer target needs.
[ "${1:-}" = "fuzz" ] && PACKAGES+=(clang-14 libfuzzer-14-dev libclang-rt-14-dev)
# `setup.sh lint` adds the formatter and clang-tidy (scripts/lint.sh).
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
