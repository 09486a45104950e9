configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/ssdo/version.h @ONLY)

# pbrt-style flat tree: each stage is a folder of lib/src; *_test.cpp files beside the
# code are the unit tests (built by tests/).
file(GLOB SSDO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*/*.cpp)
list(FILTER SSDO_SOURCES EXCLUDE REGEX "_test\\.cpp$")

add_library(ssdo SHARED ${SSDO_SOURCES})
add_library(ssdo::ssdo ALIAS ssdo)
set_target_properties(ssdo PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                      EXPORT_NAME ssdo)
target_include_directories(ssdo
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ssdo
  PRIVATE $<BUILD_INTERFACE:ssdo_flags> OpenImageIO::OpenImageIO OpenEXR::OpenEXR OpenColorIO::OpenColorIO glm::glm
          Threads::Threads PkgConfig::LIBDEFLATE)
if(SSDO_WITH_EMBREE)
  target_link_libraries(ssdo PRIVATE embree)
  target_compile_definitions(ssdo PRIVATE SSDO_WITH_EMBREE=1)
endif()
target_compile_definitions(ssdo PRIVATE
  SSDO_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/ssdo"
  SSDO_SOURCE_OCIO_DIR="${PROJECT_SOURCE_DIR}/ocio")

install(TARGETS ssdo EXPORT ssdoTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ssdo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/ssdo/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ssdo)
install(EXPORT ssdoTargets NAMESPACE ssdo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ssdo)

include(CMakePackageConfigHelpers)
configure_package_config_file(ssdoConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ssdoConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ssdo)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ssdoConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ssdoConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ssdoConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ssdo)
