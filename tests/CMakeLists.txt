find_package(GTest REQUIRED)
include(GoogleTest)

# Sanitizer builds: leaks inside third-party libraries are suppressed (tests/lsan.supp); races
# reported inside the uninstrumented third-party libraries too (tests/tsan.supp). ThreadSanitizer
# runs the code 5-15 times slower, so its per-test timeout is longer.
set(EGOTRACK_TEST_ENV "EGOTRACK_TEST=1")  # a harmless value: an empty one would unpair PROPERTIES
set(EGOTRACK_TEST_TIMEOUT 240)
set(EGOTRACK_CONSUMER_SANITIZE "")
if(EGOTRACK_SANITIZE)
  set(EGOTRACK_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  set(EGOTRACK_CONSUMER_SANITIZE "address,undefined")
endif()
if(EGOTRACK_TSAN)
  set(EGOTRACK_TEST_ENV
      "TSAN_OPTIONS=halt_on_error=1 second_deadlock_stack=1 suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp")
  set(EGOTRACK_TEST_TIMEOUT 1200)
  set(EGOTRACK_CONSUMER_SANITIZE "thread")
endif()

# Every tests/<stage>/test_<part>.cpp becomes its own executable, so stages can be worked on
# and run separately (ctest -R <part>). Shared fixtures are in tests/support/.
file(GLOB_RECURSE EGOTRACK_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${EGOTRACK_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  # Tests may include the library's private headers (src/<stage>/*.hpp) to test its internals.
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE egotrack::egotrack GTest::gtest_main fmt::fmt yaml-cpp egotrack_warnings)
  target_compile_definitions(${name} PRIVATE
    EGOTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    EGOTRACK_BINARY_DIR="${PROJECT_BINARY_DIR}"
    EGOTRACK_CLI="$<$<TARGET_EXISTS:egotrack-cli>:$<TARGET_FILE:egotrack-cli>>")
  if(TARGET egotrack-cli)
    add_dependencies(${name} egotrack-cli)
  endif()
  # The program's own pieces (apps/: config files, progress, signals), testable in-process.
  if(TARGET egotrack_appcore)
    target_link_libraries(${name} PRIVATE egotrack_appcore)
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR} PROPERTIES TIMEOUT ${EGOTRACK_TEST_TIMEOUT} ENVIRONMENT "${EGOTRACK_TEST_ENV}")
endforeach()

# The installed tree must be usable by a consumer project through find_package.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer-check
    -DCONFIG=$<CONFIG>
    -DSAMPLE_DIR=${PROJECT_SOURCE_DIR}/data/sample
    -DSANITIZE=${EGOTRACK_CONSUMER_SANITIZE}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 300 ENVIRONMENT "${EGOTRACK_TEST_ENV}")
