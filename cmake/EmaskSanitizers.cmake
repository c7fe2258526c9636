# Sanitizer and fuzzing flags, applied to the whole build so that library code
# under test is instrumented too.
#   EMASK_SANITIZE=address,undefined   (the asan preset)
#   EMASK_FUZZ=ON                      (the fuzz preset; clang only)
set(EMASK_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list, e.g. address,undefined")

if(EMASK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "EMASK_FUZZ needs clang (libFuzzer); configure with the 'fuzz' preset")
  endif()
  # fuzzer-no-link instruments every object for coverage; only fuzz
  # executables link the libFuzzer main (see emask_add_fuzzer).
  set(EMASK_SANITIZE "address,undefined")
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(EMASK_SANITIZE)
  add_compile_options(-fsanitize=${EMASK_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${EMASK_SANITIZE})
endif()
