# The programs: one folder each under apps/, named as the program, built into <build>/bin/.
# Libraries hold the work; a program parses its command line (splatcast::cli) and wires them up.
add_compile_options(${SPLATCAST_SANITIZE_IO_OPTIONS})
function(splatcast_program name)
  add_executable(${name} ${name}/main.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} splatcast::cli splatcast::warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

splatcast_program(splatcast-server splatcast::server)
target_compile_definitions(splatcast-server PRIVATE SPLATCAST_WEB_ROOT="${PROJECT_SOURCE_DIR}/client-web")
splatcast_program(splatcast-client splatcast::net splatcast::vk spdlog::spdlog)
splatcast_program(splatcast-train splatcast::train)
splatcast_program(splatcast splatcast::core splatcast::vk splatcast::protocol spdlog::spdlog)
splatcast_program(splatcast-publish splatcast::net splatcast::mocap splatcast::protocol spdlog::spdlog)
splatcast_program(splatcast-loadtest splatcast::net spdlog::spdlog Boost::headers nlohmann_json::nlohmann_json)
