add_executable(ssdo_cli main.cpp options.cpp actions.cpp sequence.cpp)
set_target_properties(ssdo_cli PROPERTIES OUTPUT_NAME ssdo)
# OpenImageIO directly for its process-wide thread attributes only (--threads), which a
# library must not set behind its host's back.
target_link_libraries(ssdo_cli PRIVATE ssdo ssdo_flags OpenImageIO::OpenImageIO)
install(TARGETS ssdo_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
