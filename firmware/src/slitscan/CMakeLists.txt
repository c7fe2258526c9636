# emask_firmware_slitscan: peripheral slit-scan panorama assembly
# (include/emask/firmware/slitscan.hpp, docs/firmware-slitscan.md). Pure
# compute, standard library only: used by emaskd and by `emask slitscan`.
add_library(emask_firmware_slitscan STATIC slitscan.cpp)
target_include_directories(emask_firmware_slitscan PUBLIC ${PROJECT_SOURCE_DIR}/firmware/include)
target_link_libraries(emask_firmware_slitscan PRIVATE emask_warnings)
