# emask_drivers: one interface per device class with real and simulated
# backends chosen at run time from board-config URLs (see docs/drivers.md).
# Device side: no OpenCV.
add_library(emask_drivers STATIC
  src/status.cpp
  src/device_url.cpp)
add_library(emask::drivers ALIAS emask_drivers)
target_include_directories(emask_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(emask_drivers PUBLIC emask::protocol PRIVATE emask_warnings)
