# Google Benchmark binaries (label bench). Each is also registered as a short
# smoke run so that ./scripts/test proves it still runs; real figures come from
# running the binary directly (see docs/benchmarks.md).
file(GLOB fragments CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(fragment IN LISTS fragments)
  include(${fragment})
endforeach()
