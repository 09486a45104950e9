# Host plugins (issue 7): integrations built on the public libssdo API only.
#   oiio/    ssdo.imageio.so — OpenImageIO format plugin reading *.ssdo recipes
#   python/  the `ssdo` Python package (pybind11)
#   farm/    the OpenJD job template and OpenCue outline that run the CLI per chunk (issue 26)
option(SSDO_BUILD_OIIO_PLUGIN "Build the OpenImageIO format plugin ssdo.imageio.so" ON)
option(SSDO_BUILD_PYTHON "Build the ssdo Python module (needs pybind11 and Python 3 development files)" ON)

# Shared by both plugins: the settings table (CLI spellings), header-only.
add_library(ssdo_plugin_common INTERFACE)
target_include_directories(ssdo_plugin_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(ssdo_plugin_common INTERFACE ssdo::ssdo)

if(SSDO_BUILD_OIIO_PLUGIN)
  add_subdirectory(oiio)
endif()
if(SSDO_BUILD_PYTHON)
  add_subdirectory(python)
endif()
add_subdirectory(farm)
