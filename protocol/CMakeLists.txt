# splatcast::protocol — the wire contract without any network stack: pose packing, message
# checks, tokens and grants, the per-connection outbox, recordings. The server and every client
# (native client, publisher, load tester, fuzzers) depend on it.
add_compile_options(${SPLATCAST_SANITIZE_IO_OPTIONS})
add_library(splatcast_protocol STATIC src/protocol.cpp src/token.cpp src/outbox.cpp src/pose_coding.cpp src/recording.cpp)
target_include_directories(splatcast_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(splatcast_protocol PUBLIC splatcast::core splatcast::proto nlohmann_json::nlohmann_json
                      PRIVATE OpenSSL::Crypto ZLIB::ZLIB spdlog::spdlog splatcast::warnings)
add_library(splatcast::protocol ALIAS splatcast_protocol)
