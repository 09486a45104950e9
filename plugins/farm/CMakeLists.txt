# Render-farm integrations (issue 26): the Open Job Description template (openjd/, a Deadline
# Cloud job bundle) and the OpenCue outline (ssdo_outline.py). They live under plugins/
# because, like the OIIO and Python plugins, they are hosts of the one ssdo pipeline: here
# the host is a farm engine that runs the `ssdo` CLI per chunk of frames (docs/farm.md).
install(FILES openjd/template.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/ssdo/farm/openjd)
install(PROGRAMS ssdo_outline.py DESTINATION ${CMAKE_INSTALL_DATADIR}/ssdo/farm)

if(NOT SSDO_BUILD_TESTS OR NOT TARGET ssdo_cli)
  return()
endif()
# The tests run the engines' own tools: openjd-cli and opencue-pyoutline, pip-installed from
# PyPI into a venv made once per build tree by the farm.venv fixture (which every farm test
# requires, so `ctest -j` never makes it twice at once; make_venv.sh also takes a lock).
# Where PyPI cannot be reached the fixture and the tests skip, saying so. Not run under the
# sanitizers: scripts/sanitize.sh builds with SSDO_BUILD_PLUGINS=OFF, and these tests check
# the farm wiring (the CLI under them is the one tests/cli checks), not memory safety.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the ssdo module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter)
if(NOT Python3_Interpreter_FOUND)
  message(STATUS "ssdo: no Python 3 interpreter; the farm tests are not registered")
  return()
endif()
set(SSDO_FARM_VENV ${CMAKE_CURRENT_BINARY_DIR}/venv)
add_test(NAME farm.venv
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make_venv.sh ${SSDO_FARM_VENV} ${Python3_EXECUTABLE}
                 ${CMAKE_CURRENT_SOURCE_DIR}/requirements.txt)
set_tests_properties(farm.venv PROPERTIES FIXTURES_SETUP ssdo_farm_venv SKIP_RETURN_CODE 77
                     TIMEOUT 900 LABELS farm)
set(SSDO_FARM_CASES
  openjd_check_passes openjd_run_chunks_match_plain_run openjd_killed_task_reruns_clean
  openjd_corrupt_frame_fails_its_task openjd_tasks_side_by_side_match_one_run
  chunk_script_removes_only_its_stale_temps opencue_outline_xml)
foreach(case ${SSDO_FARM_CASES})
  add_test(NAME farm.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/farm_tests.sh ${case} $<TARGET_FILE:ssdo_cli> ${SSDO_FARM_VENV})
  set_tests_properties(farm.${case} PROPERTIES FIXTURES_REQUIRED ssdo_farm_venv SKIP_RETURN_CODE 77
                       TIMEOUT 300 LABELS farm)
endforeach()
