# The red team's C++ routes, built out of tree against an installed needlebench as a user's
# executor or tracker is built (tests/integration/red_team.sh configures and builds it). Each
# *.cpp here is one object target, built alone: control.cpp, written the documented way, must
# compile; every other one tries a route to the truth or round the protocol and must not.
cmake_minimum_required(VERSION 3.18)
project(needlebench_red_team LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(needlebench REQUIRED)
file(GLOB routes ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(route ${routes})
  get_filename_component(name ${route} NAME_WE)
  add_library(rt_${name} OBJECT EXCLUDE_FROM_ALL ${route})
  target_link_libraries(rt_${name} PRIVATE needlebench::needlebench)
endforeach()
