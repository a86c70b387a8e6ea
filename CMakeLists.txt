cmake_minimum_required(VERSION 3.22)
project(egotrack VERSION 0.1.0 DESCRIPTION "Moving-object tracking from a moving camera" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(EGOTRACK_BUILD_APP "Build the egotrack command-line program" ON)
option(EGOTRACK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EGOTRACK_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(EGOTRACK_BUILD_PYTHON "Build the Python module when pybind11 is found" ON)
option(EGOTRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EGOTRACK_TSAN "Build with ThreadSanitizer (the tsan preset)" OFF)
option(EGOTRACK_FUZZ "Build the libFuzzer targets of tests/fuzz (the fuzz preset; needs clang)" OFF)
option(EGOTRACK_BUILD_ROS "Build the ROS 1 node, egotrack_msgs and the rosbag frame source (ros/; needs Debian's ROS packages)" OFF)

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio features2d calib3d video)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Our own warnings, applied to our targets only: dependencies come in through imported
# targets, so their headers are system headers and do not warn.
add_library(egotrack_warnings INTERFACE)
target_compile_options(egotrack_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(EGOTRACK_SANITIZE)
  target_compile_options(egotrack_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(egotrack_warnings INTERFACE -fsanitize=address,undefined)
endif()
if(EGOTRACK_TSAN)
  target_compile_options(egotrack_warnings INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(egotrack_warnings INTERFACE -fsanitize=thread)
endif()
if(EGOTRACK_FUZZ)
  # The library is instrumented for coverage; only the fuzz targets link libFuzzer's main.
  target_compile_options(egotrack_warnings INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  target_link_options(egotrack_warnings INTERFACE -fsanitize=address,undefined)
endif()

file(GLOB_RECURSE EGOTRACK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(egotrack ${EGOTRACK_SOURCES})
add_library(egotrack::egotrack ALIAS egotrack)
target_include_directories(egotrack PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# src/ holds the private headers (included as "<stage>/<name>.hpp"); only include/egotrack is
# installed, so nothing public may include them.
target_include_directories(egotrack PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(egotrack PUBLIC ${OpenCV_LIBS} Eigen3::Eigen TBB::tbb)
target_link_libraries(egotrack PRIVATE fmt::fmt yaml-cpp nlohmann_json::nlohmann_json $<BUILD_INTERFACE:egotrack_warnings>)
target_compile_features(egotrack PUBLIC cxx_std_20)
set_target_properties(egotrack PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(EGOTRACK_BUILD_APP)
  add_subdirectory(apps)
endif()
if(EGOTRACK_BUILD_ROS)
  enable_testing()
  add_subdirectory(ros)
endif()
if(EGOTRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EGOTRACK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# The Python module (python/): built when pybind11 is there, into build/python/. Not in the
# sanitizer builds, whose runtime would have to be preloaded into the interpreter.
if(EGOTRACK_BUILD_PYTHON AND NOT EGOTRACK_SANITIZE AND NOT EGOTRACK_TSAN AND NOT EGOTRACK_FUZZ)
  # Debian's interpreter, where python3-numpy and python3-pytest are and where `cmake --install`
  # puts the module; a pyenv or venv python3 earlier on PATH would be found first otherwise.
  # -DPython3_EXECUTABLE=... picks another.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "egotrack: pybind11 or Python 3 not found, no Python module (apt-get install pybind11-dev python3-pybind11)")
  endif()
endif()
if(EGOTRACK_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Install with an exported package config: find_package(egotrack CONFIG REQUIRED).
include(CMakePackageConfigHelpers)
install(TARGETS egotrack EXPORT egotrackTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/egotrack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT egotrackTargets NAMESPACE egotrack:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/egotrack)
configure_package_config_file(cmake/egotrackConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/egotrackConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/egotrack)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/egotrackConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/egotrackConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/egotrackConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/egotrack)
