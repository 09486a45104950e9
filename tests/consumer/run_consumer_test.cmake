# Installs the ssdo build tree into WORK_DIR/prefix, then configures, builds and runs
# the consumer project against it (ctest runs this script): it reads INPUT_EXR, computes,
# writes and reads back through the installed package.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${SSDO_BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/build -G ${CMAKE_GENERATOR}
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer configure failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer build failed: ${rc}")
endif()
# Run with $OCIO unset: the installed bundled config must be found on its own.
execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=OCIO
                        ${WORK_DIR}/build/consumer ${WORK_DIR}/prefix ${INPUT_EXR} ${WORK_DIR}/out.exr
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}${err}")
if(rc)
  message(FATAL_ERROR "consumer run failed: ${rc}")
endif()
