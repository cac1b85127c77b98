# Which SUNDIALS libblocksim links: BLOCKSIM_SUNDIALS = auto | source | system.
#
# source: SUNDIALS 6.4.1 built with optimisation from Debian's source package by
#         scripts/build_sundials.sh (static, position-independent archives in
#         BLOCKSIM_SUNDIALS_PREFIX), linked into libblocksim. Debian's binary packages are
#         compiled without optimisation (their debian/rules replaces the -O2 of the build
#         flags with -fcommon), which makes every CVODE and ARKODE routine -O0 code.
# system: Debian's shared libraries (libsundials-dev), as they are.
# auto:   source when scripts/build_sundials.sh has built it, else system.
#
# Sets BLOCKSIM_SUNDIALS_LIBS (what libblocksim links), BLOCKSIM_SUNDIALS_NVECSERIAL (the
# serial vector, which one test calls directly) and BLOCKSIM_SUNDIALS_USED (source|system).
set(BLOCKSIM_SUNDIALS "auto" CACHE STRING "SUNDIALS to link: auto, source (optimised, scripts/build_sundials.sh) or system")
set_property(CACHE BLOCKSIM_SUNDIALS PROPERTY STRINGS auto source system)
if(DEFINED ENV{BLOCKSIM_SUNDIALS_PREFIX})
  set(_blocksim_sundials_default "$ENV{BLOCKSIM_SUNDIALS_PREFIX}")
elseif(DEFINED ENV{XDG_CACHE_HOME})
  set(_blocksim_sundials_default "$ENV{XDG_CACHE_HOME}/blocksim/sundials-6.4.1-O3")
else()
  set(_blocksim_sundials_default "$ENV{HOME}/.cache/blocksim/sundials-6.4.1-O3")
endif()
set(BLOCKSIM_SUNDIALS_PREFIX "${_blocksim_sundials_default}" CACHE PATH
    "Where scripts/build_sundials.sh installed the optimised SUNDIALS")

set(_blocksim_sundials_config "${BLOCKSIM_SUNDIALS_PREFIX}/lib/cmake/sundials/SUNDIALSConfig.cmake")
if(BLOCKSIM_SUNDIALS STREQUAL "auto")
  if(EXISTS "${_blocksim_sundials_config}")
    set(BLOCKSIM_SUNDIALS_USED source)
  else()
    set(BLOCKSIM_SUNDIALS_USED system)
    message(STATUS "blocksim: no optimised SUNDIALS in ${BLOCKSIM_SUNDIALS_PREFIX}; using Debian's "
                   "unoptimised libraries (bash scripts/build_sundials.sh builds the fast one)")
  endif()
elseif(BLOCKSIM_SUNDIALS STREQUAL "source")
  if(NOT EXISTS "${_blocksim_sundials_config}")
    message(FATAL_ERROR "BLOCKSIM_SUNDIALS=source but ${_blocksim_sundials_config} does not exist: "
                        "run bash scripts/build_sundials.sh (or set BLOCKSIM_SUNDIALS_PREFIX)")
  endif()
  set(BLOCKSIM_SUNDIALS_USED source)
elseif(BLOCKSIM_SUNDIALS STREQUAL "system")
  set(BLOCKSIM_SUNDIALS_USED system)
else()
  message(FATAL_ERROR "BLOCKSIM_SUNDIALS must be auto, source or system, not '${BLOCKSIM_SUNDIALS}'")
endif()

set(_blocksim_sundials_components cvode arkode nvecserial sunmatrixdense sunlinsoldense sunnonlinsolfixedpoint
    sunnonlinsolnewton sunmatrixsparse sunlinsolklu)
if(BLOCKSIM_SUNDIALS_USED STREQUAL "source")
  find_package(SUNDIALS 6.4.1 EXACT REQUIRED CONFIG PATHS "${BLOCKSIM_SUNDIALS_PREFIX}" NO_DEFAULT_PATH)
  set(_blocksim_sundials_kind static)
else()
  find_package(SUNDIALS 6 REQUIRED CONFIG)
  set(_blocksim_sundials_kind shared)
endif()
set(BLOCKSIM_SUNDIALS_LIBS "")
foreach(_c IN LISTS _blocksim_sundials_components)
  list(APPEND BLOCKSIM_SUNDIALS_LIBS SUNDIALS::${_c}_${_blocksim_sundials_kind})
endforeach()
list(APPEND BLOCKSIM_SUNDIALS_LIBS SUNDIALS::KLU)
set(BLOCKSIM_SUNDIALS_NVECSERIAL SUNDIALS::nvecserial_${_blocksim_sundials_kind})
message(STATUS "blocksim: SUNDIALS ${SUNDIALS_VERSION} (${BLOCKSIM_SUNDIALS_USED}, ${_blocksim_sundials_kind})")
