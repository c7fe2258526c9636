# One libFuzzer target per decoder. Each wire format (and later each file
# reader) describes its fuzzers in a fragment NAME.cmake beside this file,
# calling emask_add_fuzzer(); seed corpora are in corpus/FUZZER/.
file(GLOB fragments CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(fragment IN LISTS fragments)
  include(${fragment})
endforeach()
