# emask_drivers_gpio: the Gpio roles layer, its libgpiod 1.6 backend and the
# simulator backend simgpio (see docs/drivers.md, docs/sim/gpio.md).
# libgpiod v2 (Debian 13) is a different API: it would be another backend
# file, not #ifs in this one.
pkg_check_modules(LIBGPIOD REQUIRED IMPORTED_TARGET libgpiod)

add_library(emask_drivers_gpio STATIC
  gpio.cpp
  edge_filter.cpp
  gpio_backends.cpp
  gpiod_chip.cpp
  simgpio_chip.cpp)
target_include_directories(emask_drivers_gpio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(emask_drivers_gpio
  PUBLIC emask_drivers_base
  PRIVATE PkgConfig::LIBGPIOD emask_warnings)

target_sources(emask-hw PRIVATE ${PROJECT_SOURCE_DIR}/drivers/tools/gpio_command.cpp)
target_link_libraries(emask-hw PRIVATE emask_drivers_gpio)
