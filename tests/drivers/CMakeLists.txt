emask_add_gtest(drivers_base_test SOURCES device_url_test.cpp status_test.cpp LIBS emask::drivers)
