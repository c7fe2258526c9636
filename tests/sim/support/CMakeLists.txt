# emask_sim_process: runs emask-sim for hardware-in-the-loop tests (any
find_package(nlohmann_json REQUIRED)
# folder's tests may link it).
add_library(emask_sim_process STATIC sim_process.cpp)
target_include_directories(emask_sim_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(emask_sim_process
  PUBLIC emask_drivers_base
  PRIVATE emask_sim_app nlohmann_json::nlohmann_json emask_warnings)
target_compile_definitions(emask_sim_process PUBLIC
  EMASK_SIM_BINARY="$<TARGET_FILE:emask-sim>"
  EMASK_SIM_BOARD_FILE="${PROJECT_SOURCE_DIR}/boards/sim/board.toml")
add_dependencies(emask_sim_process emask-sim)

emask_add_gtest(emask_sim_process_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../test/app/emask_sim_process_test.cpp
  LIBS emask_sim_process emask_sim_world
  LABELS hil)
