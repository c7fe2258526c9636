# Helpers that register tests with CTest under the project's labels:
#   unit   fast, no processes or sockets beyond the test itself
#   fuzz   corpus replay (normal builds) or a bounded libFuzzer run (fuzz build)
#   hil    against the simulated appliance (later)
#   bench  Google Benchmark binaries, run with a short min-time as a smoke test
#   lint   formatting checks

# emask_unit_tests: a target that builds what the unit-labelled tests run,
# and nothing else, so that CI's ASan/UBSan pass (`ctest -L unit`) compiles
# no HIL test, benchmark or simulator tool it would not run. Test
# executables join it through emask_add_gtest and emask_add_fuzzer; a unit
# test that runs another program names it with emask_unit_test_uses().
if(NOT TARGET emask_unit_tests)
  add_custom_target(emask_unit_tests)
endif()

# emask_unit_test_uses(TARGET ...): programs a unit-labelled test runs.
function(emask_unit_test_uses)
  foreach(t IN LISTS ARGN)
    add_dependencies(emask_unit_tests ${t})
  endforeach()
endfunction()

# emask_add_gtest(NAME SOURCES ... LIBS ... [LABELS ...] [RUN_SERIAL])   (default label: unit)
# One GoogleTest executable; every TEST() becomes its own CTest test.
# RUN_SERIAL: ctest runs these tests alone, never beside another test (for
# whole-appliance HIL runs whose simulated camera needs a core to keep real
# time on a 2-core machine).
function(emask_add_gtest name)
  cmake_parse_arguments(ARG "RUN_SERIAL" "" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main emask_warnings)
  set(serial)
  if(ARG_RUN_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" ${serial} DISCOVERY_TIMEOUT 60)
  if("unit" IN_LIST ARG_LABELS)
    add_dependencies(emask_unit_tests ${name})
  endif()
endfunction()

# emask_add_fuzzer(NAME SOURCES ... LIBS ...)
# SOURCES define LLVMFuzzerTestOneInput. The committed seed corpus lives in
# tests/fuzz/corpus/NAME/.
#  - fuzz build: a libFuzzer binary, and a CTest test (label fuzz) that fuzzes
#    for EMASK_FUZZ_SECONDS. New inputs go to a scratch directory in the build
#    tree, never into the committed corpus.
#  - other builds: the same entry point linked with a replay driver that runs
#    every corpus file once (label fuzz), so the corpus is a regression suite.
function(emask_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  set(corpus "${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/${name}")
  if(NOT IS_DIRECTORY "${corpus}")
    message(FATAL_ERROR "fuzzer ${name} has no seed corpus at ${corpus}")
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} emask_warnings)
  if(EMASK_FUZZ)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set(scratch "${CMAKE_BINARY_DIR}/fuzz-scratch/${name}")
    file(MAKE_DIRECTORY "${scratch}")
    add_test(NAME ${name}
      COMMAND ${name} -max_total_time=${EMASK_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
              -print_final_stats=1 "${scratch}" "${corpus}")
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 600)
  else()
    target_sources(${name} PRIVATE "${PROJECT_SOURCE_DIR}/tests/fuzz/replay_main.cpp")
    add_test(NAME ${name}_corpus COMMAND ${name} "${corpus}")
    set_tests_properties(${name}_corpus PROPERTIES LABELS "fuzz;unit")
    add_dependencies(emask_unit_tests ${name})
  endif()
  if(NOT TARGET emask_fuzzers)
    add_custom_target(emask_fuzzers)
  endif()
  add_dependencies(emask_fuzzers ${name})
endfunction()
