# emask_test_support: synthetic spot frames with known truth, and the
# Cramér–Rao bound for the same image model. Standard library only (no
# OpenCV), so that device-side tests can use it too.
add_library(emask_test_support STATIC
  src/random.cpp
  src/spot_model.cpp
  src/scene.cpp
  src/crlb.cpp)
target_include_directories(emask_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(emask_test_support PRIVATE emask_warnings)

emask_add_gtest(emask_test_support_test
  SOURCES test/random_test.cpp test/spot_model_test.cpp test/scene_test.cpp test/crlb_test.cpp
  LIBS emask_test_support)
