# splatcast::vk — the Vulkan compute renderer: context, decode passes, splat pipeline.
find_package(Vulkan REQUIRED)
add_library(splatcast_vk STATIC src/context.cpp src/gpu_decoder.cpp src/renderer.cpp)
target_include_directories(splatcast_vk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(splatcast_vk PUBLIC splatcast::core Vulkan::Vulkan PRIVATE splatcast::shaders splatcast::warnings)
add_library(splatcast::vk ALIAS splatcast_vk)
# Vulkan structs are initialised as {sType} with the rest zeroed, the idiom of the API. (A source
# property, so it comes after -Wextra on the command line, as clang needs.)
set_source_files_properties(src/context.cpp src/gpu_decoder.cpp src/renderer.cpp
                            PROPERTIES COMPILE_OPTIONS -Wno-missing-field-initializers)

# splatcast::net — the client side of the protocol: HTTP downloads and session connections.
add_library(splatcast_net STATIC net/src/session.cpp net/src/beast_client.cpp net/src/grpc_client.cpp net/src/model_fetch.cpp)
target_include_directories(splatcast_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/net/include)
target_link_libraries(splatcast_net PUBLIC splatcast::protocol PRIVATE nlohmann_json::nlohmann_json splatcast::proto_grpc Boost::headers splatcast::warnings)
# Public: every user of Beast in one program must see the same configuration (one ODR).
target_compile_definitions(splatcast_net PUBLIC BOOST_ASIO_NO_DEPRECATED BOOST_BEAST_USE_STD_STRING_VIEW)
target_compile_options(splatcast_net PRIVATE ${SPLATCAST_SANITIZE_IO_OPTIONS})
add_library(splatcast::net ALIAS splatcast_net)
