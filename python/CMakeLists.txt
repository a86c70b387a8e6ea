# The Python module `egotrack` (pybind11): build/python/egotrack.*.so, so that
# PYTHONPATH=build/python python3 -c 'import egotrack' works after the build.
# NO_EXTRAS: no LTO (its serial link warns and costs minutes on two cores) and no strip.
pybind11_add_module(egotrack_python MODULE NO_EXTRAS egotrack_module.cpp)
set_target_properties(egotrack_python PROPERTIES
  OUTPUT_NAME egotrack
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(egotrack_python PRIVATE egotrack::egotrack egotrack_warnings)

# Where Debian's python3 looks: /usr/lib/python3/dist-packages for the system prefix,
# <prefix>/lib/python3.X/dist-packages otherwise (/usr/local/lib/python3.11/dist-packages).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_egotrack_py_dir "lib/python3/dist-packages")
else()
  set(_egotrack_py_dir "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages")
endif()
set(EGOTRACK_PYTHON_INSTALL_DIR "${_egotrack_py_dir}" CACHE STRING "Where cmake --install puts the Python module")
install(TARGETS egotrack_python LIBRARY DESTINATION ${EGOTRACK_PYTHON_INSTALL_DIR})

if(EGOTRACK_BUILD_TESTS)
  add_test(NAME python_tests
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python_tests PROPERTIES TIMEOUT 240
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;EGOTRACK_CLI=$<$<TARGET_EXISTS:egotrack-cli>:$<TARGET_FILE:egotrack-cli>>;EGOTRACK_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
