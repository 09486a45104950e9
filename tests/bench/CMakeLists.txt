# Benchmarks: built by default, never run by ctest (tests never assert on time).
# Run: build/tests/bench/ssdo_bench, build/tests/bench/ssdo_bench_peel  (see tests/bench/README.md)
find_package(benchmark CONFIG)
if(benchmark_FOUND AND SSDO_WITH_EMBREE)
  add_executable(ssdo_bench bench_estimators.cpp)
  target_link_libraries(ssdo_bench PRIVATE ssdo ssdo_flags benchmark::benchmark)
  add_executable(ssdo_bench_peel bench_peel.cpp)
  target_link_libraries(ssdo_bench_peel PRIVATE ssdo ssdo_flags benchmark::benchmark)
endif()


# The accuracy-vs-time sweep (needs Embree for the references): accuracy/CMakeLists.txt.
if(SSDO_WITH_EMBREE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/accuracy/CMakeLists.txt)
  add_subdirectory(accuracy)
endif()
