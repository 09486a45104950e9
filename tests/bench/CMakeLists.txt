# Benchmarks: built by default, never run by ctest (tests never assert on time).
# Run: build/tests/bench/ssdo_bench, build/tests/bench/ssdo_bench_peel  (see tests/bench/README.md)
# ssdo_bench_file times the phases of a run on a given EXR (tests/bench/end_to_end.sh).
add_executable(ssdo_bench_file bench_file.cpp)
target_link_libraries(ssdo_bench_file PRIVATE ssdo ssdo_flags)
# ssdo_bench_scaling: compute()'s CPU time per sample over pixels ×4 and samples ×4.
add_executable(ssdo_bench_scaling bench_scaling.cpp)
target_link_libraries(ssdo_bench_scaling PRIVATE ssdo ssdo_flags)
find_package(benchmark CONFIG)
if(benchmark_FOUND AND SSDO_WITH_EMBREE)
  add_executable(ssdo_bench bench_estimators.cpp)
  target_link_libraries(ssdo_bench PRIVATE ssdo ssdo_flags benchmark::benchmark)
  add_executable(ssdo_bench_peel bench_peel.cpp)
  target_link_libraries(ssdo_bench_peel PRIVATE ssdo ssdo_flags benchmark::benchmark)
  # What the plan saves: --effects ao vs all, constant vs map environment, a mostly-sky
  # frame vs the full one, open tiles skipped or not (uses the internal tile-skip switch).
  add_executable(ssdo_bench_plan bench_plan.cpp)
  target_include_directories(ssdo_bench_plan PRIVATE ${PROJECT_SOURCE_DIR}/lib/src ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(ssdo_bench_plan PRIVATE ssdo ssdo_flags benchmark::benchmark glm::glm)
endif()


# The accuracy-vs-time sweep (needs Embree for the references): accuracy/CMakeLists.txt.
if(SSDO_WITH_EMBREE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/accuracy/CMakeLists.txt)
  add_subdirectory(accuracy)
endif()

# The end-to-end benchmark's own command on small frames (its input and a two-part file);
# never checks a time.
add_test(NAME bench.end_to_end_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/end_to_end_smoke.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}/tests/data)
