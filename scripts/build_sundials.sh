#!/usr/bin/env bash
# Builds SUNDIALS 6.4.1 from Debian 12's source package with optimisation, into a cache
# folder that later runs reuse, and prints that folder's path on its last line.
#
# Why: Debian's binary packages are built with -DCMAKE_C_FLAGS=-fcommon (debian/rules),
# which replaces the -O2 of Debian's build flags, so every CVODE/ARKODE routine runs as -O0
# code. This is the same source (Debian's patches applied by `apt-get source`), built
# Release (-O3) as static, position-independent archives that libblocksim links in, with
# only the packages blocksim uses: CVODE, ARKODE, the serial vector, the dense and sparse
# matrices, the dense and KLU linear solvers, the Newton and fixed-point nonlinear solvers
# (SUNDIALS always builds its band and iterative solvers with CVODE).
#
# The folder: $BLOCKSIM_SUNDIALS_PREFIX if set, else
# ${XDG_CACHE_HOME:-$HOME/.cache}/blocksim/sundials-6.4.1-O3 -- the same default CMake
# looks in (CMakeLists.txt, BLOCKSIM_SUNDIALS). A stamp file records the source version
# and the flags; the build is redone when either changes.
set -euo pipefail

VERSION=6.4.1
DEB_VERSION=6.4.1+dfsg1-3
FLAGS="-O3 -DNDEBUG -fcommon"
PREFIX="${BLOCKSIM_SUNDIALS_PREFIX:-${XDG_CACHE_HOME:-$HOME/.cache}/blocksim/sundials-$VERSION-O3}"
STAMP="$PREFIX/blocksim-build.stamp"
WANT="source=$DEB_VERSION flags=$FLAGS packages=cvode,arkode,nvecserial,dense,klu,newton,fixedpoint static-pic"

if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$WANT" ] && [ -f "$PREFIX/lib/cmake/sundials/SUNDIALSConfig.cmake" ]; then
  echo "sundials: optimised $VERSION already built"
  echo "$PREFIX"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
# apt-get source needs a deb-src entry; Debian 12 ships none. The entry names the archive's
# own keyring, so the source package is verified as the binary ones are.
if ! grep -rqs "^Types:.*deb-src" /etc/apt/sources.list.d/ && ! grep -qs "^deb-src" /etc/apt/sources.list; then
  echo "sundials: adding a deb-src entry for bookworm (/etc/apt/sources.list.d/blocksim-deb-src.sources)"
  printf 'Types: deb-src\nURIs: http://deb.debian.org/debian\nSuites: bookworm\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
    | $SUDO tee /etc/apt/sources.list.d/blocksim-deb-src.sources >/dev/null
  $SUDO apt-get update -qq
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "sundials: fetching Debian's source package sundials=$DEB_VERSION"
# A download as root cannot drop to the _apt user in a private folder: the warning says so
# and the download goes on; the archive's signature is checked either way.
(cd "$work" && apt-get source -qq "sundials=$DEB_VERSION" > apt-source.log 2>&1) \
  || { cat "$work/apt-source.log"; echo "sundials: apt-get source failed" >&2; exit 1; }
src=$(find "$work" -maxdepth 1 -type d -name "sundials-$VERSION*" | head -1)
[ -n "$src" ] || { echo "sundials: no source folder after apt-get source" >&2; exit 1; }

echo "sundials: building $VERSION ($FLAGS) into $PREFIX"
rm -rf "$PREFIX"
cmake -S "$src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release "-DCMAKE_C_FLAGS_RELEASE=$FLAGS" \
  -DCMAKE_INSTALL_PREFIX="$PREFIX" -DCMAKE_INSTALL_LIBDIR=lib \
  -DBUILD_SHARED_LIBS=OFF -DBUILD_STATIC_LIBS=ON -DCMAKE_POSITION_INDEPENDENT_CODE=ON \
  -DSUNDIALS_INDEX_SIZE=64 -DSUNDIALS_PRECISION=double \
  -DBUILD_CVODE=ON -DBUILD_ARKODE=ON -DBUILD_CVODES=OFF -DBUILD_IDA=OFF -DBUILD_IDAS=OFF -DBUILD_KINSOL=OFF \
  -DBUILD_NVECTOR_MANYVECTOR=OFF -DBUILD_FORTRAN_MODULE_INTERFACE=OFF \
  -DENABLE_MPI=OFF -DENABLE_OPENMP=OFF -DENABLE_PTHREAD=OFF -DENABLE_LAPACK=OFF \
  -DENABLE_KLU=ON -DKLU_INCLUDE_DIR=/usr/include/suitesparse -DKLU_LIBRARY_DIR=/usr/lib/x86_64-linux-gnu \
  -DEXAMPLES_ENABLE_C=OFF -DEXAMPLES_ENABLE_CXX=OFF -DEXAMPLES_INSTALL=OFF -DSUNDIALS_TEST_UNITTESTS=OFF \
  > "$work/configure.log" 2>&1 || { tail -40 "$work/configure.log"; exit 1; }
cmake --build "$work/build" -j"$(nproc)" > "$work/build.log" 2>&1 || { tail -40 "$work/build.log"; exit 1; }
cmake --install "$work/build" > "$work/install.log" 2>&1 || { tail -40 "$work/install.log"; exit 1; }
# Provenance next to the libraries: which source, which patches, which flags.
cp "$src/LICENSE" "$PREFIX/LICENSE"
ls "$src/debian/patches" > "$PREFIX/debian-patches.txt" 2>/dev/null || true
echo "$WANT" > "$STAMP"
echo "sundials: optimised $VERSION installed"
echo "$PREFIX"
