# emask_sim_gpio: the virtual GPIO chip (docs/sim/gpio.md), served on a
# simgpio socket to the firmware's simgpio backend.
find_package(Threads REQUIRED)

add_library(emask_sim_gpio STATIC virtual_gpio.cpp)
target_link_libraries(emask_sim_gpio
  PUBLIC emask_sim_world emask_protocol_sim Threads::Threads
  PRIVATE emask_warnings)

# The firmware's real role layer (open_gpio with simgpio:PATH) and raw
# protocol clients against the running chip.
emask_add_gtest(sim_gpio_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../../test/gpio/virtual_gpio_test.cpp
  LIBS emask_sim_gpio emask_drivers_gpio
  LABELS hil)
