# The demo's tools (issue 8, docs/demo.md), included by this folder's
# CMakeLists.txt:
#   emask-sim-score  the appliance's outputs against the world's truth: the
#                    scanned panorama (misregistration), the live tracks (RMS),
#                    and the inputs of the side-by-side re-render
# It reuses the whole-daemon harness's truth readers and panorama comparison
# (tests/firmware/daemon/support), so the demo scores the way the HIL tests check.
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(DEMO_TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

add_library(emask_sim_score STATIC
  sim_score_tracking.cpp
  sim_score_scan.cpp
  sim_score_performer.cpp)
target_include_directories(emask_sim_score PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(emask_sim_score
  PUBLIC emask_daemon_test_support emask::drivers nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::DEMO_TOMLPP emask_warnings)

add_executable(emask-sim-score sim_score_main.cpp)
target_link_libraries(emask-sim-score PRIVATE emask_sim_score CLI11::CLI11 emask_warnings)

emask_add_gtest(emask_sim_score_test
  SOURCES test/sim_score_test.cpp
  LIBS emask_sim_score emask_sim_tools
  LABELS unit)
target_compile_definitions(emask_sim_score_test PRIVATE
  EMASK_SIM_SCORE="$<TARGET_FILE:emask-sim-score>"
  EMASK_SIM_PERFORMANCE="$<TARGET_FILE:emask-sim-performance>")
add_dependencies(emask_sim_score_test emask-sim-score emask-sim-performance)

# emask-sim-truth-model: the head model's range from the world's truth, on
# rows that register with the scanned panorama.
add_library(emask_sim_truth_model STATIC demo_truth_model.cpp)
target_include_directories(emask_sim_truth_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(emask_sim_truth_model
  PUBLIC emask_daemon_test_support emask::drivers
  PRIVATE nlohmann_json::nlohmann_json ${OpenCV_LIBS} emask_warnings)
add_executable(emask-sim-truth-model demo_truth_model_main.cpp)
target_link_libraries(emask-sim-truth-model PRIVATE emask_sim_truth_model emask_sim_score CLI11::CLI11 emask_warnings)
target_link_libraries(emask_sim_score_test PRIVATE emask_sim_truth_model)
