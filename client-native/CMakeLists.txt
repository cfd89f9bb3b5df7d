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
