# splatcast::cli — what every program's command line shares: cli::Command (flags declared up
# front and parsed by CLI11, Debian's libcli11-dev, kept to command.cpp), UsageError and exit
# codes (run_program), lists, percentiles, process CPU time, the descriptor limit.
add_compile_options(${SPLATCAST_SANITIZE_IO_OPTIONS})
find_package(CLI11 CONFIG REQUIRED)
add_library(splatcast_cli STATIC src/command.cpp)
target_include_directories(splatcast_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(splatcast_cli PUBLIC fmt::fmt PRIVATE CLI11::CLI11 splatcast::warnings)
add_library(splatcast::cli ALIAS splatcast_cli)
