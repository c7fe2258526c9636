# emask_tracker: the on-device spot tracker (see issue 3). Pure compute:
# standard library only, so that it cross-builds for arm64 (no OpenCV).
add_library(emask_tracker STATIC
  src/strings.cpp
  src/seeds.cpp
  src/background.cpp
  src/centroid.cpp
  src/column_kernel_generic.cpp
  src/phase_correction.cpp
  src/peak_search.cpp
  src/detector.cpp
  src/association.cpp
  src/tracker.cpp)
add_library(emask::tracker ALIAS emask_tracker)
target_include_directories(emask_tracker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(emask_tracker PRIVATE emask_warnings)
set_target_properties(emask_tracker PROPERTIES POSITION_INDEPENDENT_CODE ON)

# On x86-64 the centroid's inner loop is also built for AVX2 + FMA and chosen
# at run time (cpuid); the library still runs on any x86-64. Other targets
# (arm64) use the baseline build, which the compiler vectorises for NEON.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(emask_tracker PRIVATE src/column_kernel_avx2.cpp)
  set_source_files_properties(src/column_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  target_compile_definitions(emask_tracker PRIVATE EMASK_TRACKER_AVX2_KERNEL=1)
endif()
