# The `ssdo` Python package: ssdo/__init__.py + the pybind11 extension ssdo/_ssdo.
# Built for Debian's /usr/bin/python3 (the one with python3-openimageio and numpy), not
# whichever python3 comes first on PATH; override with -DPython3_EXECUTABLE=...
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the ssdo module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  # With Python3 found first, pybind11 uses it (its "new FindPython mode").
  find_package(pybind11 2.6 CONFIG)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(WARNING "ssdo: Python 3 development files or pybind11 not found; the Python module is not built "
                  "and plugin_python will fail (install python3-dev and pybind11-dev: scripts/setup.sh)")
  if(SSDO_BUILD_TESTS AND SSDO_BUILD_CLI)
    # Registered anyway, failing with the reason: a missing package must not hide the test.
    add_test(NAME plugin_python
             COMMAND sh -c "echo 'plugin_python: the Python module was not built (Python 3 development files or pybind11 not found at configure time: install python3-dev and pybind11-dev, scripts/setup.sh, then reconfigure)' >&2; exit 1")
  endif()
  return()
endif()
message(STATUS "ssdo: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}")

set(SSDO_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/site/ssdo)  # PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}/site
pybind11_add_module(ssdo_python MODULE ssdo_module.cpp)
set_target_properties(ssdo_python PROPERTIES OUTPUT_NAME _ssdo LIBRARY_OUTPUT_DIRECTORY ${SSDO_PYTHON_PACKAGE_DIR})
target_link_libraries(ssdo_python PRIVATE ssdo::ssdo ssdo_plugin_common ssdo_flags)

# The pure-Python half of the package, copied beside the extension.
add_custom_command(OUTPUT ${SSDO_PYTHON_PACKAGE_DIR}/__init__.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SSDO_PYTHON_PACKAGE_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/ssdo/__init__.py ${SSDO_PYTHON_PACKAGE_DIR}/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ssdo/__init__.py
  COMMENT "ssdo Python package: __init__.py")
add_custom_target(ssdo_python_files ALL DEPENDS ${SSDO_PYTHON_PACKAGE_DIR}/__init__.py)
add_dependencies(ssdo_python ssdo_python_files)

set(SSDO_PYTHON_INSTALL_DIR
    ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages
    CACHE STRING "Where the ssdo Python package is installed (relative to the prefix)")
set_target_properties(ssdo_python PROPERTIES INSTALL_RPATH "$ORIGIN/../../..")  # .../lib/pythonX.Y/site-packages/ssdo → lib
install(TARGETS ssdo_python LIBRARY DESTINATION ${SSDO_PYTHON_INSTALL_DIR}/ssdo)
install(FILES ssdo/__init__.py DESTINATION ${SSDO_PYTHON_INSTALL_DIR}/ssdo)

if(SSDO_BUILD_TESTS AND SSDO_BUILD_CLI)
  add_test(NAME plugin_python
           COMMAND ${CMAKE_COMMAND} -E env --unset=OIIO_LIBRARY_PATH PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}/site
                   ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_ssdo_python.py $<TARGET_FILE:ssdo_cli>)
  set_tests_properties(plugin_python PROPERTIES TIMEOUT 300)
endif()
