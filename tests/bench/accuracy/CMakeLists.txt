# The accuracy-vs-time sweep (tests/bench/README.md, docs/accuracy.md): run it with
# bash tests/bench/accuracy/run.sh OUTDIR. Public API only (compute() routes
# Settings::estimator to the horizon estimators), plus the unit tests' interior mask
# (tests/test_util.cpp, which needs gtest's library but not its main).
add_executable(ssdo_accuracy_sweep accuracy_sweep.cpp ${PROJECT_SOURCE_DIR}/tests/test_util.cpp)
target_include_directories(ssdo_accuracy_sweep PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(ssdo_accuracy_sweep PRIVATE ssdo ssdo_flags OpenImageIO::OpenImageIO GTest::gtest)
target_compile_definitions(ssdo_accuracy_sweep PRIVATE SSDO_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
# Beside the other benchmarks: build/tests/bench/ssdo_accuracy_sweep.
set_target_properties(ssdo_accuracy_sweep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/..)
# The benchmark's own command, end to end on a small grid (the sweep, the plot, the shot
# mode against the fixture's own passes); never checks a time.
add_test(NAME bench.accuracy_sweep_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.sh $<TARGET_FILE:ssdo_accuracy_sweep>
                 ${PROJECT_SOURCE_DIR}/tests/data)
