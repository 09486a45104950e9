cmake_minimum_required(VERSION 3.20)
project(ssdo VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Screen-Space Directional Occlusion for renderer AOVs")

option(SSDO_BUILD_TESTS "Build the tests" ON)
option(SSDO_BUILD_CLI "Build the ssdo command" ON)
option(SSDO_BUILD_PLUGINS "Build the host plugins" ON)
option(SSDO_WITH_EMBREE "Use Embree for the built-in scenes and ray-traced references" ON)
option(SSDO_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SSDO_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang only; instruments ssdo with fuzzer + ASan + UBSan)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)

find_package(OpenImageIO 2.4 CONFIG REQUIRED)
find_package(OpenEXR 3.1 CONFIG REQUIRED)
# Debian installs OpenColorIOConfig.cmake straight into /usr/share/cmake, where
# find_package does not look by itself.
find_package(OpenColorIO 2.1 CONFIG REQUIRED PATHS /usr/share/cmake)
find_package(glm CONFIG REQUIRED)

# Two Debian 12 packaging slips would stop the generate step: OpenImageIO's config lists
# /usr/include/opencv4 (OpenCV is not a dependency of libopenimageio-dev), and
# OpenColorIO's config, installed straight into /usr/share/cmake, computes its prefix as
# "/" and lists "/include". Non-existent include paths are dropped (the real headers sit
# in /usr/include, a default search path).
function(ssdo_drop_missing_includes target)
  get_target_property(_inc ${target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _inc)
    return()
  endif()
  set(_ok "")
  foreach(_dir IN LISTS _inc)
    if(EXISTS "${_dir}" OR _dir MATCHES "^[$]<")
      list(APPEND _ok "${_dir}")
    endif()
  endforeach()
  set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_ok}")
endfunction()
ssdo_drop_missing_includes(OpenImageIO::OpenImageIO)
ssdo_drop_missing_includes(OpenImageIO::OpenImageIO_Util)
ssdo_drop_missing_includes(OpenColorIO::OpenColorIO)
find_package(Threads REQUIRED)
# libdeflate compresses the result part's ZIP chunks (lib/src/exr/zip_part.h); it has no
# CMake config in Debian 12, only a pkg-config file.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
if(SSDO_WITH_EMBREE)
  find_package(embree 3 CONFIG REQUIRED)
endif()

# Flags shared by every target of this project (not exported to consumers' flags).
add_library(ssdo_flags INTERFACE)
target_compile_options(ssdo_flags INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter>)
if(SSDO_SANITIZE)
  target_compile_options(ssdo_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(ssdo_flags INTERFACE -fsanitize=address,undefined)
endif()
if(SSDO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SSDO_FUZZ needs clang and its libFuzzer (-DCMAKE_CXX_COMPILER=clang++-14); see scripts/fuzz.sh")
  endif()
  # Our targets only: OIIO, OpenEXR and OCIO are the uninstrumented system builds.
  target_compile_options(ssdo_flags INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                         -fno-omit-frame-pointer -g -Wno-unknown-warning-option)
  target_link_options(ssdo_flags INTERFACE -fsanitize=address,undefined)
endif()

if(SSDO_BUILD_TESTS)
  enable_testing()  # before the subdirectories, so plugins/ can register their tests too
endif()

add_subdirectory(lib)
if(SSDO_BUILD_CLI)
  add_subdirectory(cli)
endif()
if(SSDO_BUILD_PLUGINS)
  add_subdirectory(plugins)
endif()
install(DIRECTORY ocio/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ssdo/ocio)

if(SSDO_BUILD_TESTS)
  add_subdirectory(tests)
endif()
