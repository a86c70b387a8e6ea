find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
# highgui only here: the library stays headless; --show's window is the program's (live_view.cpp).
find_package(OpenCV 4 REQUIRED COMPONENTS highgui)

# apps/main.cpp and the apps/cmd_*.cpp subcommands make the program; every other apps/*.cpp
# (config files, progress line, signal handling) goes into egotrack_appcore, a static library
# the program and the tests both link, so those pieces can be tested in-process.
file(GLOB EGOTRACK_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
set(EGOTRACK_APPCORE_SOURCES ${EGOTRACK_APP_SOURCES})
list(FILTER EGOTRACK_APPCORE_SOURCES EXCLUDE REGEX "/(main|cmd_[^/]*)\\.cpp$")
list(FILTER EGOTRACK_APP_SOURCES INCLUDE REGEX "/(main|cmd_[^/]*)\\.cpp$")

add_library(egotrack_appcore STATIC ${EGOTRACK_APPCORE_SOURCES})
target_include_directories(egotrack_appcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(egotrack_appcore PUBLIC egotrack::egotrack fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp opencv_highgui egotrack_warnings)

# The ROS build reads rosbags too (egotrack track BAG --topic T): ros/'s bag source.
if(EGOTRACK_BUILD_ROS)
  target_link_libraries(egotrack_appcore PRIVATE egotrack_ros)
  target_compile_definitions(egotrack_appcore PRIVATE EGOTRACK_WITH_ROS=1)
endif()

add_executable(egotrack-cli ${EGOTRACK_APP_SOURCES})
set_target_properties(egotrack-cli PROPERTIES OUTPUT_NAME egotrack)
target_link_libraries(egotrack-cli PRIVATE egotrack_appcore egotrack::egotrack CLI11::CLI11 nlohmann_json::nlohmann_json
  fmt::fmt spdlog::spdlog yaml-cpp egotrack_warnings)
install(TARGETS egotrack-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
