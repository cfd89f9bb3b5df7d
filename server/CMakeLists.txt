# splatcast::server — the room hub, the avatar store, metrics, and the Beast and gRPC transports.
# Debian ships cnats' CMake config without the static library it names, so pkg-config finds it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(NATS REQUIRED IMPORTED_TARGET libnats)
add_compile_options(${SPLATCAST_SANITIZE_IO_OPTIONS})
add_library(splatcast_server STATIC src/hub.cpp src/avatar_store.cpp src/metrics.cpp src/demo_publisher.cpp src/local_connection.cpp src/static_files.cpp src/tcp_probe.cpp
                                    src/http_server.cpp src/ws_session.cpp src/ws_wire.cpp src/grpc_server.cpp src/nats_bus.cpp)
target_include_directories(splatcast_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(splatcast_server PUBLIC splatcast::protocol Boost::headers spdlog::spdlog
                      PRIVATE splatcast::proto_grpc gRPC::grpc++_reflection PkgConfig::NATS splatcast::warnings)
target_compile_definitions(splatcast_server PUBLIC BOOST_ASIO_NO_DEPRECATED BOOST_BEAST_USE_STD_STRING_VIEW)
# The fan-out's batched sends (ws_wire.h: one io_uring per I/O thread) use Debian's liburing.
pkg_check_modules(URING_SEND REQUIRED IMPORTED_TARGET liburing)
target_link_libraries(splatcast_server PRIVATE PkgConfig::URING_SEND)
# Asio on io_uring instead of epoll (Debian's liburing): an experiment measured in the README.
option(SPLATCAST_IO_URING "splatcast-server: Asio's io_uring backend" OFF)
if(SPLATCAST_IO_URING)
  pkg_check_modules(URING REQUIRED IMPORTED_TARGET liburing)
  target_compile_definitions(splatcast_server PUBLIC BOOST_ASIO_HAS_IO_URING BOOST_ASIO_DISABLE_EPOLL)
  target_link_libraries(splatcast_server PUBLIC PkgConfig::URING)
endif()
add_library(splatcast::server ALIAS splatcast_server)
