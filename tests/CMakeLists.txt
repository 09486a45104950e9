find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# Unit tests live beside the code they test (lib/src/<stage>/<name>_test.cpp).
file(GLOB SSDO_UNIT_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/src/*/*_test.cpp)
add_executable(ssdo_tests ${SSDO_UNIT_TESTS} test_util.cpp)
target_include_directories(ssdo_tests PRIVATE ${PROJECT_SOURCE_DIR}/lib/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ssdo_tests PRIVATE ssdo ssdo_flags GTest::gtest_main OpenImageIO::OpenImageIO OpenEXR::OpenEXR glm::glm)
if(SSDO_WITH_EMBREE)
  target_link_libraries(ssdo_tests PRIVATE embree)
  target_compile_definitions(ssdo_tests PRIVATE SSDO_WITH_EMBREE=1)
endif()
target_compile_definitions(ssdo_tests PRIVATE SSDO_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(ssdo_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

if(SSDO_BUILD_CLI)
  add_subdirectory(cli)
endif()

# The consumer test: install this build into a scratch prefix, then configure and build
# a tiny project with find_package(ssdo CONFIG) against it, and run it: it reads the
# Cycles fixture, computes and writes through the installed package.
add_test(NAME consumer_find_package
         COMMAND ${CMAKE_COMMAND}
                 -DSSDO_BUILD_DIR=${PROJECT_BINARY_DIR}
                 -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
                 -DINPUT_EXR=${CMAKE_CURRENT_SOURCE_DIR}/data/spheres.exr
                 -DCMAKE_GENERATOR=${CMAKE_GENERATOR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(consumer_find_package PROPERTIES TIMEOUT 600)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

# Hard cases: numerically hard inputs and bad files (tests/hardcases, see hard_cases.md).
add_subdirectory(hardcases)
# libFuzzer harnesses: clang only, built by scripts/fuzz.sh (-DSSDO_FUZZ=ON).
if(SSDO_FUZZ)
  add_subdirectory(fuzz)
endif()
