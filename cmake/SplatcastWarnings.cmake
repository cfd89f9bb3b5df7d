# One INTERFACE target carrying the project's warning flags; link it PRIVATE to our own targets.
add_library(splatcast_warnings INTERFACE)
target_compile_options(splatcast_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wunused -Woverloaded-virtual -Wformat=2 -Wimplicit-fallthrough)
if(SPLATCAST_WERROR)
  target_compile_options(splatcast_warnings INTERFACE -Werror)
endif()
add_library(splatcast::warnings ALIAS splatcast_warnings)
