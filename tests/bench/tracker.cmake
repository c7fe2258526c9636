# tracker_bench: the spot tracker against a typical OpenCV integration
# (threshold + connected components), in the same run. OpenCV is allowed here,
# never in tracker/. Real figures: docs/benchmarks.md (release build).
find_package(benchmark REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_executable(tracker_bench ${CMAKE_CURRENT_LIST_DIR}/tracker_bench.cpp)
target_include_directories(tracker_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(tracker_bench PRIVATE emask_tracker emask_test_support benchmark::benchmark
                      opencv_core opencv_imgproc emask_warnings)

# Smoke run: proves the binary works, its numbers mean nothing.
add_test(NAME tracker_bench COMMAND tracker_bench --benchmark_min_time=0.01)
set_tests_properties(tracker_bench PROPERTIES LABELS bench TIMEOUT 600)
