# Programs: the `splatcast` CLI, the mocap publisher and the load tester.
add_library(splatcast_tools_args INTERFACE)
target_include_directories(splatcast_tools_args INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(splatcast_tools_args INTERFACE fmt::fmt)
add_library(splatcast::tools_args ALIAS splatcast_tools_args)

# splatcast::mocap — live mocap ingest: the VMC protocol (OSC over UDP) through oscpack, which
# Debian ships without a CMake or pkg-config file.
find_path(OSCPACK_INCLUDE_DIR osc/OscReceivedElements.h PATH_SUFFIXES oscpack REQUIRED)
find_library(OSCPACK_LIBRARY oscpack REQUIRED)
add_library(splatcast_mocap STATIC mocap/vmc.cpp)
target_include_directories(splatcast_mocap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(splatcast_mocap SYSTEM PUBLIC ${OSCPACK_INCLUDE_DIR})
target_link_libraries(splatcast_mocap PUBLIC splatcast::core ${OSCPACK_LIBRARY} PRIVATE spdlog::spdlog nlohmann_json::nlohmann_json
                      splatcast::warnings)
add_library(splatcast::mocap ALIAS splatcast_mocap)

add_executable(splatcast splatcast/main.cpp)
target_link_libraries(splatcast PRIVATE splatcast::core splatcast::vk splatcast::protocol splatcast::tools_args spdlog::spdlog splatcast::warnings)

add_executable(splatcast-publish publish/main.cpp)
target_link_libraries(splatcast-publish PRIVATE splatcast::net splatcast::mocap splatcast::protocol splatcast::tools_args spdlog::spdlog splatcast::warnings)

add_executable(splatcast-loadtest loadtest/main.cpp)
target_link_libraries(splatcast-loadtest PRIVATE splatcast::net splatcast::tools_args spdlog::spdlog Boost::headers
                      nlohmann_json::nlohmann_json splatcast::warnings)
