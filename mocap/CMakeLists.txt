# splatcast::mocap — live mocap ingest: the VMC protocol (OSC over UDP) through oscpack, which
# Debian ships without a CMake or pkg-config file.
find_path(OSCPACK_INCLUDE_DIR osc/OscReceivedElements.h PATH_SUFFIXES oscpack REQUIRED)
find_library(OSCPACK_LIBRARY oscpack REQUIRED)
add_library(splatcast_mocap STATIC src/vmc.cpp src/landmarks.cpp)
target_include_directories(splatcast_mocap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(splatcast_mocap SYSTEM PUBLIC ${OSCPACK_INCLUDE_DIR})
target_link_libraries(splatcast_mocap PUBLIC splatcast::core ${OSCPACK_LIBRARY} PRIVATE spdlog::spdlog nlohmann_json::nlohmann_json
                      splatcast::warnings)
add_library(splatcast::mocap ALIAS splatcast_mocap)
# The VMC receiver is socket code (SPLATCAST_SANITIZE_IO_OPTIONS); the landmark solver is numeric and keeps -O2.
set_source_files_properties(src/vmc.cpp PROPERTIES COMPILE_OPTIONS "${SPLATCAST_SANITIZE_IO_OPTIONS}")
