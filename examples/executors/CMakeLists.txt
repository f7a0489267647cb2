# The example executor: a library the needlebench binary links (app/needlebench.cpp registers
# it), and its GoogleTest (ctest label examples).
add_library(nb_example_executors STATIC lpc_retry.cpp)
target_include_directories(nb_example_executors PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(nb_example_executors PRIVATE ${NB_WARNINGS})
target_link_libraries(nb_example_executors PUBLIC needlebench_lib)

add_executable(test_examples lpc_retry_test.cpp)
target_include_directories(test_examples PRIVATE ${CMAKE_SOURCE_DIR}/tests/execution)
target_compile_options(test_examples PRIVATE ${NB_WARNINGS})
target_link_libraries(test_examples PRIVATE nb_example_executors GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_examples DISCOVERY_TIMEOUT 60 PROPERTIES LABELS examples)
