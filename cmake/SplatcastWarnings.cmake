# One INTERFACE target carrying the project's warning flags; link it PRIVATE to our own targets.
add_library(splatcast_warnings INTERFACE)
target_compile_options(splatcast_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wunused -Woverloaded-virtual -Wformat=2 -Wimplicit-fallthrough)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports -Wrestrict false positives inside libstdc++'s std::string concatenation at -O3
  # (GCC bug 105329); nothing of ours can trigger the real diagnostic.
  target_compile_options(splatcast_warnings INTERFACE -Wno-restrict)
endif()
if(SPLATCAST_WERROR)
  target_compile_options(splatcast_warnings INTERFACE -Werror)
endif()
add_library(splatcast::warnings ALIAS splatcast_warnings)
