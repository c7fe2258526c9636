# emaskd, the appliance daemon (docs/firmware.md), and the pure pieces it is
# built from. Device side: drivers/, tracker/ and protocol/ only; no OpenCV.
#
#   emask_firmware_PART   one library per piece, in src/PART/CMakeLists.txt:
#                           config    board files (boards/<board>/board.toml)
#                           slitscan  peripheral panorama assembly (also `emask slitscan`)
#                           store     the crash-safe session store
#   src/daemon/           emaskd and its parts (src/daemon/CMakeLists.txt)
foreach(part IN ITEMS config slitscan store daemon)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${part}/CMakeLists.txt)
    add_subdirectory(src/${part})
  endif()
endforeach()
