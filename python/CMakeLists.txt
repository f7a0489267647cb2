# The Python layer (may depend on everything; src/ does not depend on it):
#   needlebench_python  shared library: the bindings and the Python executor glue, without
#                       libpython (the python3 process or the CLI provides it)
#   _core               the extension module, in BUILD/python/needlebench/ beside the package's
#                       pure-Python files (copied from python/needlebench/)
# Import from the build tree: PYTHONPATH=BUILD/python PYTHON -c "import needlebench".
add_library(needlebench_python SHARED bindings.cpp bind_common.cpp bind_errors.cpp bind_geometry.cpp
                                     bind_plans.cpp bind_context.cpp bind_experiments.cpp
                                     bind_trial.cpp python_executor.cpp)
set_target_properties(needlebench_python PROPERTIES CXX_VISIBILITY_PRESET hidden
                                                    VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(needlebench_python PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(needlebench_python PRIVATE ${NB_WARNINGS})
target_link_libraries(needlebench_python PUBLIC needlebench_lib pybind11::pybind11)

set(NB_PY_PACKAGE ${CMAKE_BINARY_DIR}/python/needlebench)
# NO_EXTRAS: no LTO (its serial-LTRANS note is a warning), visibility set here instead.
pybind11_add_module(needlebench_py_core MODULE NO_EXTRAS module.cpp)
set_target_properties(needlebench_py_core PROPERTIES OUTPUT_NAME _core CXX_VISIBILITY_PRESET hidden
                                                     LIBRARY_OUTPUT_DIRECTORY ${NB_PY_PACKAGE})
target_compile_options(needlebench_py_core PRIVATE ${NB_WARNINGS})
target_link_libraries(needlebench_py_core PRIVATE needlebench_python)

file(GLOB NB_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/needlebench/*.py)
set(NB_PY_COPIED "")
foreach(f ${NB_PY_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${NB_PY_PACKAGE}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${NB_PY_PACKAGE}/${name}
                     DEPENDS ${f})
  list(APPEND NB_PY_COPIED ${NB_PY_PACKAGE}/${name})
endforeach()
add_custom_target(needlebench_py_package ALL DEPENDS ${NB_PY_COPIED})
add_dependencies(needlebench_py_core needlebench_py_package)

# Installed: _core and the package's .py files into NB_PYTHON_INSTALL_DIR/needlebench, the glue
# library beside libneedlebench.so; relative RPATHs, as for the CLI.
file(RELATIVE_PATH nb_py_to_lib /nb/${NB_PYTHON_INSTALL_DIR}/needlebench /nb/${CMAKE_INSTALL_LIBDIR})
set_target_properties(needlebench_py_core PROPERTIES INSTALL_RPATH "$ORIGIN/${nb_py_to_lib}")
set_target_properties(needlebench_python PROPERTIES INSTALL_RPATH "$ORIGIN")
install(TARGETS needlebench_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS needlebench_py_core LIBRARY DESTINATION ${NB_PYTHON_INSTALL_DIR}/needlebench)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/needlebench/ DESTINATION ${NB_PYTHON_INSTALL_DIR}/needlebench
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)

# pytest (python/tests via ctest, label python): the module from this build tree.
add_test(NAME pytest_needlebench
         COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/python/tests)
set_tests_properties(pytest_needlebench PROPERTIES
  LABELS python TIMEOUT 900
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;NB_SOURCE_DIR=${CMAKE_SOURCE_DIR};NB_BUILD_DIR=${CMAKE_BINARY_DIR}")
