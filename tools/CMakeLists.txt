# Programs: the `splatcast` CLI.
add_executable(splatcast splatcast/main.cpp)
target_link_libraries(splatcast PRIVATE splatcast::core splatcast::vk spdlog::spdlog splatcast::warnings)
