# yade-bcm: bonded-cell fracture plug-in for YADE 2025.x (with CGAL polyhedra).
#
# Configure against an existing YADE source tree and its CMake build folder:
#   cmake -S . -B build -DYADE_SOURCE_DIR=/path/trunk-2025.2.0 -DYADE_BUILD_DIR=/path/build
# (scripts/setup does this for the YADE it builds).  Compile definitions and flags are read from
# YADE's own build (the pkg_polyhedra target), because class layouts depend on them.
cmake_minimum_required(VERSION 3.16)
project(yade-bcm LANGUAGES CXX)

set(YADE_SOURCE_DIR "" CACHE PATH "YADE 2025.x source tree (the folder holding core/, lib/, pkg/)")
set(YADE_BUILD_DIR "" CACHE PATH "YADE's CMake build folder for that tree (holds config.py)")
set(YADE_INSTALL_PREFIX "" CACHE PATH "YADE installation prefix; empty: the prefix YADE was configured with")
option(BCM_BUILD_TESTS "Build the C++ unit tests (needs GoogleTest)" ON)

# ---------------------------------------------------------------- find and check YADE
foreach(var YADE_SOURCE_DIR YADE_BUILD_DIR)
  if(NOT ${var})
    message(FATAL_ERROR "yade-bcm: set -D${var}=... (see README.md, or run scripts/setup which builds YADE and sets it)")
  endif()
endforeach()
if(NOT EXISTS "${YADE_SOURCE_DIR}/pkg/polyhedra/Polyhedra.hpp")
  message(FATAL_ERROR "yade-bcm: YADE_SOURCE_DIR=${YADE_SOURCE_DIR} is not a YADE source tree with pkg/polyhedra/Polyhedra.hpp")
endif()
set(_yade_config "${YADE_BUILD_DIR}/config.py")
set(_yade_flags "${YADE_BUILD_DIR}/CMakeFiles/pkg_polyhedra.dir/flags.make")
if(NOT EXISTS "${_yade_config}" OR NOT EXISTS "${_yade_flags}")
  message(FATAL_ERROR "yade-bcm: YADE_BUILD_DIR=${YADE_BUILD_DIR} is not a configured YADE build folder with polyhedra "
                      "(missing config.py or CMakeFiles/pkg_polyhedra.dir/flags.make); configure YADE with -DENABLE_CGAL=ON")
endif()

# Reads  name='value'  from YADE's config.py.
function(yade_config_value name out)
  file(STRINGS "${_yade_config}" _line REGEX "^${name}=")
  list(GET _line 0 _line)
  string(REGEX REPLACE "^${name}='([^']*)'.*" "\\1" _value "${_line}")
  set(${out} "${_value}" PARENT_SCOPE)
endfunction()
yade_config_value(version YADE_VERSION)
yade_config_value(suffix YADE_SUFFIX)
yade_config_value(libPATH YADE_LIBPATH)
yade_config_value(prefix YADE_CONFIGURED_PREFIX)
file(STRINGS "${_yade_config}" _features REGEX "^features=")
string(REGEX REPLACE "^features=.([^']*).*" "\\1" _features_list "${_features}")

file(READ "${YADE_SOURCE_DIR}/RELEASE" YADE_SOURCE_VERSION)
string(STRIP "${YADE_SOURCE_VERSION}" YADE_SOURCE_VERSION)
if(NOT YADE_VERSION STREQUAL YADE_SOURCE_VERSION)
  message(FATAL_ERROR "yade-bcm: the YADE build in ${YADE_BUILD_DIR} is version '${YADE_VERSION}' but the headers in "
                      "${YADE_SOURCE_DIR} are version '${YADE_SOURCE_VERSION}'; both must come from the same tree")
endif()
if(NOT YADE_VERSION MATCHES "^2025\\.")
  message(FATAL_ERROR "yade-bcm: needs YADE 2025.x, found ${YADE_VERSION}")
endif()

file(STRINGS "${_yade_flags}" _defines REGEX "^CXX_DEFINES = ")
file(STRINGS "${_yade_flags}" _flags REGEX "^CXX_FLAGS = ")
file(STRINGS "${_yade_flags}" _includes REGEX "^CXX_INCLUDES = ")
string(REGEX REPLACE "^CXX_[A-Z]+ = " "" _defines "${_defines}")
string(REGEX REPLACE "^CXX_[A-Z]+ = " "" _flags "${_flags}")
string(REGEX REPLACE "^CXX_[A-Z]+ = " "" _includes "${_includes}")
separate_arguments(_defines UNIX_COMMAND "${_defines}")
separate_arguments(_flags UNIX_COMMAND "${_flags}")
separate_arguments(_includes UNIX_COMMAND "${_includes}")
list(FILTER _defines EXCLUDE REGEX "_EXPORTS$")
set(YADE_COMPILE_OPTIONS ${_defines} ${_flags})
set(YADE_INCLUDE_DIRS "")
foreach(_inc IN LISTS _includes)
  string(REGEX REPLACE "^-I" "" _inc "${_inc}")
  list(APPEND YADE_INCLUDE_DIRS "${_inc}")
endforeach()

if(NOT _features MATCHES "CGAL" OR NOT "-DYADE_CGAL" IN_LIST YADE_COMPILE_OPTIONS)
  message(FATAL_ERROR "yade-bcm: the YADE in ${YADE_BUILD_DIR} was built without CGAL (features:${_features_list}); "
                      "Polyhedra needs it: reconfigure YADE with -DENABLE_CGAL=ON (scripts/setup does)")
endif()

if(NOT YADE_INSTALL_PREFIX)
  set(YADE_INSTALL_PREFIX "${YADE_CONFIGURED_PREFIX}")
endif()
set(YADE_LIB_DIR "${YADE_INSTALL_PREFIX}/${YADE_LIBPATH}/yade${YADE_SUFFIX}")
set(YADE_EXECUTABLE "${YADE_INSTALL_PREFIX}/bin/yade${YADE_SUFFIX}")
message(STATUS "yade-bcm: YADE ${YADE_VERSION} (features:${_features_list}), libraries in ${YADE_LIB_DIR}")

# YADE's flags already hold the optimisation level; do not stack CMake's on top of them.
set(CMAKE_CXX_FLAGS_RELEASE "")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-g")
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(Boost REQUIRED COMPONENTS python311 system)
find_package(Python3 REQUIRED COMPONENTS Development)
find_library(GMP_LIBRARY gmp REQUIRED)
find_library(MPFR_LIBRARY mpfr REQUIRED)

# ---------------------------------------------------------------- pure core (no YADE)
# Geometry, interface law and checks: testable without a scene.  Compiled with YADE's flags anyway,
# since Eigen's memory layout depends on them and these objects go into the plug-in.
add_library(bcm_core STATIC
  pkg/common/Validation.cpp
  pkg/geometry/ExactPolytope.cpp
  pkg/geometry/Tessellation.cpp
  pkg/geometry/YadeShape.cpp
  pkg/geometry/SharedFaces.cpp
  pkg/law/LocalSolvers.cpp
  pkg/law/InterfaceLaw.cpp
  pkg/geometry/ContactPoints.cpp
  pkg/geometry/MassProperties.cpp
  pkg/geometry/CellPairContact.cpp
  pkg/solver/ContactProblem.cpp
  pkg/solver/Nlgs.cpp
  pkg/solver/IndependentParts.cpp
  pkg/solver/LawResidual.cpp
  pkg/solver/ProximalNewton.cpp
  pkg/solver/RigidAggregate.cpp
  pkg/solver/InnerImpulses.cpp
  pkg/solver/ProblemFile.cpp
)
target_include_directories(bcm_core PUBLIC "${PROJECT_SOURCE_DIR}/pkg" /usr/include/eigen3)
target_compile_options(bcm_core PUBLIC ${YADE_COMPILE_OPTIONS})
# OpenMP: YADE is built with it (-fopenmp in its flags); NLGS sweeps in domains use it
find_package(OpenMP REQUIRED COMPONENTS CXX)
target_link_libraries(bcm_core PUBLIC ${GMP_LIBRARY} ${MPFR_LIBRARY} OpenMP::OpenMP_CXX)
# CHOLMOD (Debian's libsuitesparse-dev): the supernodal Cholesky of a rigid fragment's inner problem
# (MoreauJeanSolver.rigidIntact); without it Eigen's simplicial LDLT, ~50x slower on 10,000 cells
find_library(CHOLMOD_LIBRARY cholmod)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
if(CHOLMOD_LIBRARY AND CHOLMOD_INCLUDE_DIR)
  target_compile_definitions(bcm_core PUBLIC BCM_HAVE_CHOLMOD)
  target_include_directories(bcm_core PUBLIC "${CHOLMOD_INCLUDE_DIR}")
  target_link_libraries(bcm_core PUBLIC ${CHOLMOD_LIBRARY})
else()
  message(WARNING "yade-bcm: CHOLMOD not found (apt-get install libsuitesparse-dev): rigid fragments' checks use Eigen's slower LDLT")
endif()
# The local solves and sweeps are small fixed-size Eigen products: at YADE's -O2 they stay out-of-line
# calls (and bind to libyade.so's copies through the PLT).  -O3 inlines them; hidden inline copies bind
# locally.  Hidden visibility for these files' own functions too (pure functions, no type crosses a library
# boundary): a call between them is then direct, and may be inlined, instead of an interposable call through
# the PLT (the local solves are called once or twice per point update).  Measured in docs/benchmarks.md.
set_source_files_properties(pkg/law/LocalSolvers.cpp pkg/law/InterfaceLaw.cpp pkg/solver/ContactProblem.cpp
                            pkg/solver/Nlgs.cpp pkg/solver/LawResidual.cpp pkg/solver/ProximalNewton.cpp
                            PROPERTIES COMPILE_OPTIONS "-O3;-fvisibility=hidden;-fvisibility-inlines-hidden")

# ---------------------------------------------------------------- the YADE plug-in
find_library(YADE_CORE_LIBRARY yade PATHS "${YADE_LIB_DIR}" NO_DEFAULT_PATH)
if(NOT YADE_CORE_LIBRARY)
  message(FATAL_ERROR "yade-bcm: libyade.so not found in ${YADE_LIB_DIR}: install YADE first (make install in its build folder)")
endif()
add_library(yade_bcm SHARED
  pkg/yade/BondedCellMat.cpp
  pkg/yade/CellContactGeom.cpp
  pkg/yade/CellContactPhys.cpp
  pkg/yade/CellFunctors.cpp
  pkg/yade/FlightTimeStepper.cpp
  pkg/yade/MoreauJeanSolver.cpp
  pkg/yade/RigidFragments.cpp
)
target_include_directories(yade_bcm PRIVATE ${YADE_INCLUDE_DIRS})
target_link_libraries(yade_bcm PRIVATE bcm_core ${YADE_CORE_LIBRARY} Boost::python311 Python3::Python)
set_target_properties(yade_bcm PROPERTIES INSTALL_RPATH "${YADE_LIB_DIR}")
install(TARGETS yade_bcm LIBRARY DESTINATION "${YADE_LIB_DIR}/bcm")

# The native half of the `bcm` Python package.  Its name does not start with "lib", so YADE does not
# load it as a plug-in; bcm/__init__.py imports it from the same folder.
add_library(bcm_native MODULE
  pkg/python/NativeModule.cpp
  pkg/python/GeometryBindings.cpp
  pkg/python/SceneBindings.cpp
)
target_include_directories(bcm_native PRIVATE ${YADE_INCLUDE_DIRS})
target_link_libraries(bcm_native PRIVATE bcm_core ${YADE_CORE_LIBRARY} Boost::python311 Python3::Python)
set_target_properties(bcm_native PROPERTIES PREFIX "" OUTPUT_NAME "_bcm_native" INSTALL_RPATH "${YADE_LIB_DIR}")
install(TARGETS bcm_native LIBRARY DESTINATION "${YADE_LIB_DIR}/bcm")

# A step's contact problem, written by MoreauJeanSolver.dumpFile, solved and timed without YADE.
add_executable(bcm_solve_problem pkg/tools/solve_problem.cpp)
target_link_libraries(bcm_solve_problem PRIVATE bcm_core)

# Where the launcher (scripts/yade-bcm) finds this YADE and the installed plug-in.
file(WRITE "${PROJECT_BINARY_DIR}/bcm-paths.sh"
  "YADE_EXECUTABLE='${YADE_EXECUTABLE}'\nBCM_PLUGIN='${YADE_LIB_DIR}/bcm/libyade_bcm.so'\n")

# ---------------------------------------------------------------- the Python packages, for plain YADE
# bcm and bcmpost are copied into YADE's library folder (py-bcm/, not YADE's own py/, which YADE puts in
# front of PYTHONPATH: the launcher's checkout must stay first), and a .pth file in the site-packages of
# YADE's Python appends that folder to sys.path, so that a bare `yade-2025.2.0 script.py` can `import bcm`.
set(BCM_PYTHON_DIR "${YADE_LIB_DIR}/py-bcm")
file(STRINGS "${YADE_BUILD_DIR}/CMakeCache.txt" _yade_python REGEX "^PYTHON_EXECUTABLE:")
string(REGEX REPLACE "^[^=]*=" "" _yade_python "${_yade_python}")
if(NOT _yade_python)
  set(_yade_python /usr/bin/python3)
endif()
execute_process(COMMAND "${_yade_python}" -c "import site; print(site.getsitepackages()[0])"
                OUTPUT_VARIABLE _site_packages OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _site_result)
if(NOT _site_result EQUAL 0 OR NOT _site_packages)
  message(FATAL_ERROR "yade-bcm: cannot ask ${_yade_python} (YADE's Python) for its site-packages folder; "
                      "set -DBCM_PTH_DIR=<a folder Python reads .pth files from>")
endif()
set(BCM_PTH_DIR "${_site_packages}" CACHE PATH "where the .pth file that puts bcm and bcmpost on YADE's sys.path goes")
file(WRITE "${PROJECT_BINARY_DIR}/yade-bcm${YADE_SUFFIX}.pth" "${BCM_PYTHON_DIR}\n")
# a file deleted from the checkout must not survive in the installed copy
install(CODE "file(REMOVE_RECURSE \"\$ENV{DESTDIR}${BCM_PYTHON_DIR}\")")
install(DIRECTORY scripts/bcm scripts/bcmpost DESTINATION "${BCM_PYTHON_DIR}"
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(FILES "${PROJECT_BINARY_DIR}/yade-bcm${YADE_SUFFIX}.pth" DESTINATION "${BCM_PTH_DIR}")
message(STATUS "yade-bcm: Python packages into ${BCM_PYTHON_DIR}, found by YADE through ${BCM_PTH_DIR}/yade-bcm${YADE_SUFFIX}.pth")

# ---------------------------------------------------------------- C++ unit tests
if(BCM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_executable(bcm_unit_tests
    tests/unit/test_validation.cpp
    tests/unit/test_tessellation.cpp
    tests/unit/test_law.cpp
    tests/unit/test_contact_points.cpp
    tests/unit/test_solvers.cpp
    tests/unit/test_rigid_aggregate.cpp
    tests/unit/test_inner_impulses.cpp
    tests/unit/test_disjoint_sets.cpp
    tests/unit/test_independent_parts.cpp
  )
  target_link_libraries(bcm_unit_tests PRIVATE bcm_core GTest::gtest GTest::gtest_main)
  include(GoogleTest)
  gtest_discover_tests(bcm_unit_tests)
endif()
