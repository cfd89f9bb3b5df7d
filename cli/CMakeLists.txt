# splatcast::cli — what every program's command line shares: flags and --help (Args), lists,
# exit codes, percentiles, process CPU time, the descriptor limit.
add_library(splatcast_cli INTERFACE)
target_include_directories(splatcast_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(splatcast_cli INTERFACE fmt::fmt)
add_library(splatcast::cli ALIAS splatcast_cli)
