# libFuzzer targets (the `fuzz` preset: clang, -fsanitize=fuzzer,address,undefined). Each
# tests/fuzz/fuzz_<name>.cpp becomes build-fuzz/bin/fuzz_<name>; seeds in corpus/<name>/.
# docs/reliability.md has the command that runs each for 60 s.
file(GLOB EGOTRACK_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${EGOTRACK_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE egotrack::egotrack egotrack_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
