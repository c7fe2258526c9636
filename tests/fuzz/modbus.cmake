# Modbus fuzzer (corpus in corpus/modbus_map/): a random register map through
# validate(), then plans, block decodes and request PDUs against it.
emask_add_fuzzer(modbus_map SOURCES ${CMAKE_CURRENT_LIST_DIR}/modbus_map.cpp LIBS emask_protocol_modbus)
