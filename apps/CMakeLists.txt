find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)

file(GLOB EGOTRACK_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(egotrack-cli ${EGOTRACK_APP_SOURCES})
set_target_properties(egotrack-cli PROPERTIES OUTPUT_NAME egotrack)
target_link_libraries(egotrack-cli PRIVATE egotrack::egotrack CLI11::CLI11 nlohmann_json::nlohmann_json
  fmt::fmt spdlog::spdlog yaml-cpp egotrack_warnings)
install(TARGETS egotrack-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
