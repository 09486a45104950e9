# ssdo.imageio.so: an OpenImageIO 2.4 ImageInput plugin for *.ssdo recipes.
# Hosts find it through OIIO_LIBRARY_PATH (a folder holding <fmt>.imageio.so files).
find_package(nlohmann_json 3 CONFIG REQUIRED)

# The format name is both the file name stem and the prefix of the exported symbols. (OIIO
# treats "<format>:" metadata as private to that format, so ssdo's own metadata is named
# "ssdo/…" and survives with this plugin loaded; see README.md.)
set(SSDO_OIIO_FORMAT_NAME ssdo CACHE STRING "Format name of the OIIO plugin (<name>.imageio.so)")
if(NOT SSDO_OIIO_FORMAT_NAME MATCHES "^[a-z][a-z0-9_]*$")
  message(FATAL_ERROR "SSDO_OIIO_FORMAT_NAME must be a lower-case identifier, got '${SSDO_OIIO_FORMAT_NAME}'")
endif()
add_library(ssdo_oiio_plugin MODULE ssdo_input.cpp)
target_compile_definitions(ssdo_oiio_plugin PRIVATE SSDO_OIIO_FORMAT=${SSDO_OIIO_FORMAT_NAME})
set_target_properties(ssdo_oiio_plugin PROPERTIES
  OUTPUT_NAME ${SSDO_OIIO_FORMAT_NAME} PREFIX "" SUFFIX ".imageio.so"
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/imageio
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(ssdo_oiio_plugin PRIVATE ssdo::ssdo ssdo_plugin_common OpenImageIO::OpenImageIO
                                               nlohmann_json::nlohmann_json ssdo_flags)
# Installed beside libssdo; point OIIO_LIBRARY_PATH at ${prefix}/lib/ssdo/imageio.
set(SSDO_OIIO_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/ssdo/imageio CACHE STRING
    "Where ssdo.imageio.so is installed (relative to the prefix)")
set_target_properties(ssdo_oiio_plugin PROPERTIES INSTALL_RPATH "$ORIGIN/../..")
install(TARGETS ssdo_oiio_plugin LIBRARY DESTINATION ${SSDO_OIIO_PLUGIN_INSTALL_DIR})

if(SSDO_BUILD_TESTS AND SSDO_BUILD_CLI)
  find_program(SSDO_OIIOTOOL oiiotool)
  if(SSDO_OIIOTOOL AND EXISTS /usr/bin/python3)
    add_test(NAME plugin_oiio_recipe
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_oiio_plugin.sh
                     $<TARGET_FILE_DIR:ssdo_oiio_plugin> $<TARGET_FILE:ssdo_cli> ${SSDO_OIIOTOOL}
                     ${CMAKE_CURRENT_SOURCE_DIR}/example ${CMAKE_CURRENT_SOURCE_DIR}/compare_exr.py
                     ${SSDO_OIIO_FORMAT_NAME})
    set_tests_properties(plugin_oiio_recipe PROPERTIES TIMEOUT 300)
  else()
    # A missing tool must not make the test vanish: it is registered, and fails saying why.
    message(WARNING "ssdo: oiiotool or /usr/bin/python3 not found: plugin_oiio_recipe will fail "
                    "(install the Debian packages openimageio-tools and python3-openimageio: scripts/setup.sh)")
    add_test(NAME plugin_oiio_recipe
             COMMAND sh -c "echo 'plugin_oiio_recipe: oiiotool or /usr/bin/python3 not found at configure time: install openimageio-tools and python3-openimageio (scripts/setup.sh), then reconfigure' >&2; exit 1")
  endif()
endif()
