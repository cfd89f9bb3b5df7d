# GPU shaders: GLSL compute shaders, with the contract's generated includes (contract/), compiled to SPIR-V
# (compute passes as NAME.comp → kSpirvName; the quads' vertex and fragment stages as quad.vert → kSpirvQuadVert)
# with glslang and embedded as uint32 arrays (headers under the build tree).
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

set(gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen}/splatcast)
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
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.1 -I${SPLATCAST_CONTRACT_GEN} -I${CMAKE_CURRENT_SOURCE_DIR} --vn ${symbol}
            -o ${out} ${CMAKE_CURRENT_SOURCE_DIR}/${source}
    DEPENDS ${source} common.glsl decode_common.glsl raster_common.glsl ${SPLATCAST_CONTRACT_GLSL}
    COMMENT "Compiling ${source} to SPIR-V")
  list(APPEND spirv_headers ${out})
endforeach()

add_custom_target(splatcast_shaders DEPENDS ${spirv_headers})
add_dependencies(splatcast_shaders splatcast_contract_gen)
add_library(splatcast_shader_headers INTERFACE)
add_dependencies(splatcast_shader_headers splatcast_shaders)
target_include_directories(splatcast_shader_headers INTERFACE ${gen})
target_link_libraries(splatcast_shader_headers INTERFACE splatcast::contract)
add_library(splatcast::shaders ALIAS splatcast_shader_headers)
