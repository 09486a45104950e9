add_executable(ssdo_cli main.cpp options.cpp actions.cpp sequence.cpp)
set_target_properties(ssdo_cli PROPERTIES OUTPUT_NAME ssdo)
target_link_libraries(ssdo_cli PRIVATE ssdo ssdo_flags)
install(TARGETS ssdo_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
