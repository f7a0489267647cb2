# The example executor: a library the needlebench binary links (app/needlebench.cpp registers
# it), and its GoogleTest (ctest label examples).
#
# The same file builds it out of tree against an installed needlebench, as a user's executor
# is built (README "Installing"; the ctest it_install_find_package does this):
#   cmake -S examples/executors -B build-ex -DCMAKE_PREFIX_PATH=PREFIX && cmake --build build-ex
# giving build-ex/needlebench_examples, a needlebench command line with lpc_retry registered
# (main.cpp).
if(NOT TARGET needlebench::needlebench)
  cmake_minimum_required(VERSION 3.18)
  project(needlebench_examples LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  find_package(needlebench REQUIRED)
  set(NB_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
  set(nb_out_of_tree ON)
endif()

add_library(nb_example_executors STATIC lpc_retry.cpp)
target_include_directories(nb_example_executors PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(nb_example_executors PRIVATE ${NB_WARNINGS})
target_link_libraries(nb_example_executors PUBLIC needlebench::needlebench)

if(nb_out_of_tree)
  add_executable(needlebench_examples main.cpp)
  target_compile_options(needlebench_examples PRIVATE ${NB_WARNINGS})
  target_link_libraries(needlebench_examples PRIVATE nb_example_executors needlebench::cli)
  return()
endif()

add_executable(test_examples lpc_retry_test.cpp)
target_include_directories(test_examples PRIVATE ${CMAKE_SOURCE_DIR}/tests/execution)
target_compile_options(test_examples PRIVATE ${NB_WARNINGS})
target_link_libraries(test_examples PRIVATE nb_example_executors GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_examples DISCOVERY_TIMEOUT 60 PROPERTIES LABELS examples)
