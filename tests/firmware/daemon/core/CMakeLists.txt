# emaskd's command line: --check and refusing an invalid board (label hil:
# these run the real binary, some against emask-sim).
if(TARGET emaskd AND TARGET emask_daemon_test_support)
  emask_add_gtest(emaskd_cli_test
    SOURCES emaskd_cli_test.cpp
    LIBS emask_daemon_test_support emask_sim_process
    LABELS hil)
  target_compile_definitions(emaskd_cli_test PRIVATE
    EMASK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
