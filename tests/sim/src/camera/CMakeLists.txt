# emask_sim_camera: the virtual camera behind the simcam socket (docs/sim/camera.md).
add_library(emask_sim_camera STATIC
  virtual_camera.cpp
  sensor_config.cpp
  truth_writer.cpp)
target_link_libraries(emask_sim_camera PUBLIC emask_sim_world emask_protocol_sim PRIVATE emask_warnings)
# The real renderer, when it is built (emask-sim passes make_renderer in the
# options; the camera itself only needs the Renderer interface).
if(TARGET emask_sim_render)
  target_link_libraries(emask_sim_camera PUBLIC emask_sim_render)
endif()

# The real simcam:PATH backend against the virtual camera, with a test
# renderer that writes each frame's mid-exposure time and angle into its pixels.
set(test_dir ${CMAKE_CURRENT_SOURCE_DIR}/../../test/camera)
emask_add_gtest(sim_camera_test
  SOURCES ${test_dir}/virtual_camera_test.cpp ${test_dir}/test_renderer.cpp ${test_dir}/raw_client_test.cpp
  LIBS emask_sim_camera emask_drivers_camera
  LABELS hil)
emask_add_gtest(sim_camera_sensor_test
  SOURCES ${test_dir}/sensor_config_test.cpp
  LIBS emask_sim_camera)
target_include_directories(sim_camera_sensor_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
