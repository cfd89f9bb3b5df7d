# GPU shaders: struct layouts generated from layouts.def (C++, GLSL and, for the web client, WGSL), GLSL shaders compiled to SPIR-V
# (compute passes as NAME.comp → kSpirvName; the quads' vertex and fragment stages as quad.vert → kSpirvQuadVert)
# with glslang and embedded as uint32 arrays (headers under the build tree).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

set(gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen}/splatcast)
add_custom_command(
  OUTPUT ${gen}/splatcast/gpu_layouts.h ${gen}/gpu_layouts.glsl ${gen}/gpu_layouts.wgsl
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/gen_layouts.py ${CMAKE_CURRENT_SOURCE_DIR}/layouts.def
          ${gen}/splatcast/gpu_layouts.h ${gen}/gpu_layouts.glsl ${gen}/gpu_layouts.wgsl
  DEPENDS gen_layouts.py layouts.def
  COMMENT "Generating GPU struct layouts")

set(spirv_headers)
foreach(shader decode_features.comp decode_nodes.comp decode_gaussians.comp project.comp scan_blocks.comp scan_sums.comp
               scan_add.comp pairs.comp emit.comp radix_hist.comp radix_scatter.comp ranges.comp raster.comp quad.vert
               quad.frag quad_resolve.comp)
  set(source ${shader})
  get_filename_component(stage ${shader} LAST_EXT)
  get_filename_component(shader ${shader} NAME_WE)
  string(SUBSTRING ${stage} 1 -1 stage)
  if(NOT stage STREQUAL "comp")
    set(shader ${shader}_${stage})
  endif()
  set(out ${gen}/splatcast/${shader}.spv.h)
  string(REPLACE "_" ";" parts ${shader})
  set(symbol "kSpirv")
  foreach(p ${parts})
    string(SUBSTRING ${p} 0 1 first)
    string(TOUPPER ${first} first)
    string(SUBSTRING ${p} 1 -1 rest)
    string(APPEND symbol ${first}${rest})
  endforeach()
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.1 -I${gen} -I${CMAKE_CURRENT_SOURCE_DIR} --vn ${symbol}
            -o ${out} ${CMAKE_CURRENT_SOURCE_DIR}/${source}
    DEPENDS ${source} common.glsl decode_common.glsl raster_common.glsl ${gen}/gpu_layouts.glsl
    COMMENT "Compiling ${source} to SPIR-V")
  list(APPEND spirv_headers ${out})
endforeach()

add_custom_target(splatcast_shaders DEPENDS ${spirv_headers} ${gen}/splatcast/gpu_layouts.h)
add_library(splatcast_shader_headers INTERFACE)
add_dependencies(splatcast_shader_headers splatcast_shaders)
target_include_directories(splatcast_shader_headers INTERFACE ${gen})
add_library(splatcast::shaders ALIAS splatcast_shader_headers)
