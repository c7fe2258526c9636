# emask_sim_render: the scene renderer and the virtual subject
# (include/emask/sim/render.hpp, docs/sim/render.md). Standard library only.
add_library(emask_sim_render STATIC
  subject.cpp
  sensor.cpp
  scene.cpp
  renderer.cpp)
target_link_libraries(emask_sim_render PUBLIC emask_sim_world PRIVATE emask_warnings)
target_include_directories(emask_sim_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The noise loop's sqrt must not set errno, or it cannot be vectorised; the
# renderer never needs errno from maths (inputs are clamped first).
target_compile_options(emask_sim_render PRIVATE -fno-math-errno)

set(render_test_dir ${CMAKE_CURRENT_SOURCE_DIR}/../../test/render)
emask_add_gtest(emask_sim_render_test
  SOURCES ${render_test_dir}/subject_test.cpp ${render_test_dir}/render_test.cpp ${render_test_dir}/sensor_test.cpp
  LIBS emask_sim_render)
target_include_directories(emask_sim_render_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(emask_sim_render_test PRIVATE EMASK_SIM_DATA_DIR="${EMASK_SIM_DATA_DIR}")

# Google Benchmark (label bench): a short smoke run here; real figures from a
# release build (docs/sim/render.md).
find_package(benchmark REQUIRED)
add_executable(render_bench ${CMAKE_CURRENT_SOURCE_DIR}/../../bench/render_bench.cpp)
target_include_directories(render_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(render_bench PRIVATE emask_sim_render benchmark::benchmark emask_warnings)
target_compile_definitions(render_bench PRIVATE EMASK_SIM_DATA_DIR="${EMASK_SIM_DATA_DIR}")
add_test(NAME render_bench COMMAND render_bench --benchmark_min_time=0.01)
set_tests_properties(render_bench PROPERTIES LABELS bench TIMEOUT 600)
