cmake_minimum_required(VERSION 3.18)
project(needlebench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)

# Debian's mujocoConfig.cmake names a non-existent include dir (/usr/include/libqhull_r), so the
# imported target cannot be used; find the library and header directly.
find_library(MUJOCO_LIBRARY NAMES mujoco REQUIRED)
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
# omplConfig.cmake also links boost libraries and ODE that OMPL's shared library already
# carries; link libompl itself.
find_library(OMPL_LIBRARY NAMES ompl REQUIRED)
find_path(OMPL_INCLUDE_DIRS ompl/config.h PATH_SUFFIXES ompl-1.5 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
enable_testing()
include(GoogleTest)

set(NB_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion)

# Python: the needlebench module and Python executors (also inside the CLI), with pybind11.
# Debian's numpy, pytest and matplotlib are for /usr/bin/python3, so that one is preferred.
if(EXISTS /usr/bin/python3 AND NOT DEFINED PYTHON_EXECUTABLE)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for the needlebench module")
endif()
find_package(pybind11 CONFIG QUIET)
option(NB_PYTHON "Build the Python module and Python executors (needs pybind11)" ${pybind11_FOUND})
if(NB_PYTHON AND NOT pybind11_FOUND)
  message(FATAL_ERROR "NB_PYTHON=ON but pybind11 was not found (Debian: pybind11-dev python3-dev)")
endif()
option(NB_EXAMPLES "Build examples/executors into the needlebench binary" ON)

# One library: every module folder under src/ except the CLI. Shared, so that the CLI, the
# Python module and an embedded interpreter in the CLI all use one copy of it.
file(GLOB_RECURSE NB_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(FILTER NB_LIB_SOURCES EXCLUDE REGEX "/src/cli/")
# Developer aid: -DNB_MODULES="geometry;robot;sim" builds only those modules (and their tests).
set(NB_MODULES "" CACHE STRING "Build only these src/ modules (empty: all)")
if(NB_MODULES)
  set(kept "")
  foreach(src ${NB_LIB_SOURCES})
    foreach(mod ${NB_MODULES})
      if(src MATCHES "/src/${mod}/")
        list(APPEND kept ${src})
      endif()
    endforeach()
  endforeach()
  set(NB_LIB_SOURCES ${kept})
endif()
# Installed headers: <prefix>/include/needlebench/<module>/*.hpp, included as in src/.
set(NB_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/needlebench)
add_library(needlebench_lib SHARED ${NB_LIB_SOURCES})
add_library(needlebench::needlebench ALIAS needlebench_lib)
set_target_properties(needlebench_lib PROPERTIES OUTPUT_NAME needlebench)
# Calls inside the library may be inlined as in a static one (no ELF interposition).
target_compile_options(needlebench_lib PRIVATE -fno-semantic-interposition)
target_include_directories(needlebench_lib PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src>
                                                  $<INSTALL_INTERFACE:${NB_INSTALL_INCLUDEDIR}>)
# Third-party headers are system includes so their warnings are not ours. Installed, the package
# config finds MuJoCo and OMPL again (needlebench::mujoco, needlebench::ompl).
target_include_directories(needlebench_lib SYSTEM PUBLIC
                           $<BUILD_INTERFACE:${OMPL_INCLUDE_DIRS}> $<BUILD_INTERFACE:${MUJOCO_INCLUDE_DIR}>)
target_compile_options(needlebench_lib PRIVATE ${NB_WARNINGS})
# The revision and source state the library is built from (util/build_info.hpp): regenerated at
# every build, rewritten only when it changes, so that an unchanged tree rebuilds nothing.
set(NB_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_target(nb_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${NB_GENERATED_DIR}/nb_build_info.hpp
          -P ${CMAKE_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${NB_GENERATED_DIR}/nb_build_info.hpp
  VERBATIM)
# The hash of the physics code (sim::physicsCodeHash; the file list is cmake/physics_code.cmake's):
# re-run at every build in the same way, so that an edited or added file changes it.
add_custom_target(nb_physics_code
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${NB_GENERATED_DIR}/nb_physics_code.hpp
          -P ${CMAKE_SOURCE_DIR}/cmake/physics_code.cmake
  BYPRODUCTS ${NB_GENERATED_DIR}/nb_physics_code.hpp
  VERBATIM)
file(MAKE_DIRECTORY ${NB_GENERATED_DIR})
add_dependencies(needlebench_lib nb_build_info nb_physics_code)
target_include_directories(needlebench_lib PRIVATE ${NB_GENERATED_DIR})
target_compile_definitions(needlebench_lib PUBLIC
  $<BUILD_INTERFACE:NB_COMPILER="${CMAKE_CXX_COMPILER_ID}-${CMAKE_CXX_COMPILER_VERSION}">)
# The source tree, for `bench`'s default experiment and the tests' data, on those files alone: a
# checkout's path in every compile line would make each checkout miss the compiler cache.
set(NB_SOURCE_DIR_DEFINITION NB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(needlebench_lib PUBLIC
  $<BUILD_INTERFACE:${MUJOCO_LIBRARY}> $<INSTALL_INTERFACE:needlebench::mujoco>
  Eigen3::Eigen
  $<BUILD_INTERFACE:${OMPL_LIBRARY}> $<INSTALL_INTERFACE:needlebench::ompl>
  yaml-cpp ${OpenCV_LIBS} nlohmann_json::nlohmann_json Threads::Threads OSMesa)

# The command line: a library of its commands, and the binary (app/) that builds the executor
# registry and calls it.
file(GLOB NB_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_library(needlebench_cli STATIC ${NB_CLI_SOURCES})
add_library(needlebench::cli ALIAS needlebench_cli)
set_target_properties(needlebench_cli PROPERTIES EXPORT_NAME cli)
target_compile_options(needlebench_cli PRIVATE ${NB_WARNINGS})
target_link_libraries(needlebench_cli PUBLIC needlebench_lib CLI11::CLI11)
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/cli/bench_command.cpp PROPERTIES
  COMPILE_DEFINITIONS ${NB_SOURCE_DIR_DEFINITION})

if(NB_EXAMPLES)
  add_subdirectory(examples/executors)
endif()
if(NB_PYTHON)
  # Where `cmake --install` puts the Python package (relative to the prefix): Debian's layout
  # for the Python found, on /usr/bin/python3's sys.path for the prefixes /usr and /usr/local.
  execute_process(COMMAND ${PYTHON_EXECUTABLE} -c "import sys; print('%d.%d' % sys.version_info[:2])"
                  OUTPUT_VARIABLE NB_PYTHON_VERSION OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(nb_python_dir_default lib/python3/dist-packages)
  else()
    set(nb_python_dir_default lib/python${NB_PYTHON_VERSION}/dist-packages)
  endif()
  set(NB_PYTHON_INSTALL_DIR ${nb_python_dir_default} CACHE STRING
      "Install directory of the needlebench Python package, relative to the prefix")
  add_subdirectory(python)
endif()

# The binary's executor registry (app/registry.cpp), shared with the fuzzing driver.
add_library(nb_app_registry STATIC ${CMAKE_SOURCE_DIR}/app/registry.cpp)
target_compile_options(nb_app_registry PRIVATE ${NB_WARNINGS})
target_link_libraries(nb_app_registry PUBLIC needlebench_lib)
if(NB_EXAMPLES)
  target_link_libraries(nb_app_registry PUBLIC nb_example_executors)
  target_compile_definitions(nb_app_registry PRIVATE NB_WITH_EXAMPLES=1)
endif()
if(NB_PYTHON)
  # The package the embedded interpreter imports: the installed one beside an installed binary
  # (NB_PYTHON_INSTALLED, relative to the binary's directory), else the build tree's.
  file(RELATIVE_PATH nb_bin_to_python /nb/${CMAKE_INSTALL_BINDIR} /nb/${NB_PYTHON_INSTALL_DIR})
  target_link_libraries(nb_app_registry PUBLIC needlebench_python pybind11::embed)
  target_compile_definitions(nb_app_registry PRIVATE NB_WITH_PYTHON=1
                             NB_PYTHON_DIR="${CMAKE_BINARY_DIR}/python"
                             NB_PYTHON_INSTALLED="${nb_bin_to_python}")
endif()
add_executable(needlebench ${CMAKE_SOURCE_DIR}/app/needlebench.cpp)
target_compile_options(needlebench PRIVATE ${NB_WARNINGS})
target_link_libraries(needlebench PRIVATE needlebench_cli nb_app_registry)
# scripts/fuzz's driver: the command line run many times in one process (tests/fuzz/).
add_executable(needlebench_fuzz_driver ${CMAKE_SOURCE_DIR}/tests/fuzz/cli_driver.cpp)
target_include_directories(needlebench_fuzz_driver PRIVATE ${CMAKE_SOURCE_DIR}/app)
target_compile_options(needlebench_fuzz_driver PRIVATE ${NB_WARNINGS})
target_link_libraries(needlebench_fuzz_driver PRIVATE needlebench_cli nb_app_registry)

# Installing (cmake --install BUILD [--prefix DIR]): the CLI, the library and its headers (every
# src/**/*.hpp, by directory), the CLI's static library (a program of one's own with one's own
# executors: needlebench::cli), the Python package (for the Python CMake found, in Debian's
# layout: <prefix>/lib/python3/dist-packages for /usr, else <prefix>/lib/python3.X/dist-packages,
# on /usr/bin/python3's path for /usr/local) and a CMake package: find_package(needlebench)
# gives needlebench::needlebench and needlebench::cli (cmake/needlebenchConfig.cmake.in).
# RPATHs are relative, so an install under any --prefix finds its own libneedlebench.so.
set_target_properties(needlebench_lib PROPERTIES EXPORT_NAME needlebench)
file(RELATIVE_PATH NB_BIN_TO_LIB /nb/${CMAKE_INSTALL_BINDIR} /nb/${CMAKE_INSTALL_LIBDIR})
set_target_properties(needlebench PROPERTIES INSTALL_RPATH "$ORIGIN/${NB_BIN_TO_LIB}")
install(TARGETS needlebench_lib needlebench_cli EXPORT needlebenchTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${NB_INSTALL_INCLUDEDIR})
install(TARGETS needlebench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The referee (src/referee/) and the context's wiring (execution/wiring.hpp) are the runner's:
# not installed, so that an executor or a tracker built against the package cannot include them
# (tests/integration/install.sh checks both ways; tests/red_team builds against the prefix).
install(DIRECTORY ${CMAKE_SOURCE_DIR}/src/ DESTINATION ${NB_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp"
        PATTERN "referee" EXCLUDE
        PATTERN "wiring.hpp" EXCLUDE)
set(NB_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/needlebench)
install(EXPORT needlebenchTargets NAMESPACE needlebench:: DESTINATION ${NB_CMAKE_INSTALL_DIR})
include(CMakePackageConfigHelpers)
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/needlebenchConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/needlebenchConfig.cmake
                              INSTALL_DESTINATION ${NB_CMAKE_INSTALL_DIR}
                              PATH_VARS CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/needlebenchConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/needlebenchConfig.cmake
              ${CMAKE_BINARY_DIR}/needlebenchConfigVersion.cmake
        DESTINATION ${NB_CMAKE_INSTALL_DIR})
# The experiment files, for the installed CLI's users and its `bench` default.
install(DIRECTORY ${CMAKE_SOURCE_DIR}/experiments/ DESTINATION ${CMAKE_INSTALL_DATADIR}/needlebench/experiments)

# Benchmarks (Google Benchmark), one executable.
file(GLOB NB_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
if(NB_BENCH_SOURCES)
  add_executable(needlebench_bench ${NB_BENCH_SOURCES})
  target_compile_options(needlebench_bench PRIVATE ${NB_WARNINGS})
  target_link_libraries(needlebench_bench PRIVATE needlebench_lib benchmark::benchmark benchmark::benchmark_main)
endif()

# Tests: one GoogleTest executable per folder under tests/, mirroring src/.
file(GLOB NB_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_SOURCE_DIR}/tests/*)
foreach(dir ${NB_TEST_DIRS})
  get_filename_component(module ${dir} NAME)
  if(NB_MODULES AND NOT module IN_LIST NB_MODULES)
    continue()
  endif()
  if(IS_DIRECTORY ${dir})
    file(GLOB module_tests CONFIGURE_DEPENDS ${dir}/*_test.cpp)
    if(module_tests)
      add_executable(test_${module} ${module_tests})
      target_compile_options(test_${module} PRIVATE ${NB_WARNINGS})
      target_link_libraries(test_${module} PRIVATE needlebench_lib GTest::gtest GTest::gtest_main)
      target_compile_definitions(test_${module} PRIVATE ${NB_SOURCE_DIR_DEFINITION})
      set(module_properties LABELS ${module} ENVIRONMENT "NB_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
      if(module STREQUAL "regression")
        # The unsharded smoke run is the integration fixture's (tests/integration/tests.cmake),
        # shared with the sharding tests instead of run again (without ctest, the test runs it).
        list(APPEND module_properties FIXTURES_REQUIRED nb_smoke_reference
             ENVIRONMENT_MODIFICATION "NB_SMOKE_REFERENCE=set:${CMAKE_BINARY_DIR}/it_sharding/reference")
      endif()
      gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES ${module_properties})
    endif()
  endif()
endforeach()
# Integration tests of the CLI live in tests/cli/CMakeLists.txt-free scripts, added here.
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/integration/tests.cmake)
  include(${CMAKE_SOURCE_DIR}/tests/integration/tests.cmake)
endif()
