# emask_warnings: an interface target every emask target links, so that all
# first-party code is held to the same warning level. System headers
# (-isystem) are not affected.
add_library(emask_warnings INTERFACE)
target_compile_options(emask_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
  -Wmissing-declarations -Wformat=2 -Wimplicit-fallthrough)
if(EMASK_WERROR)
  target_compile_options(emask_warnings INTERFACE -Werror)
endif()
