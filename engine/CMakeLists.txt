# The numerical engine: a C++20 library (find_package(modeshaper)) plus one C ABI.
configure_file(include/modeshaper/version.h.in
  ${CMAKE_CURRENT_BINARY_DIR}/include/modeshaper/version.h @ONLY)

file(GLOB_RECURSE MODESHAPER_ENGINE_SOURCES CONFIGURE_DEPENDS src/*.cc)
list(FILTER MODESHAPER_ENGINE_SOURCES EXCLUDE REGEX "c_api_export\\.cc$")
add_library(modeshaper ${MODESHAPER_ENGINE_SOURCES})
add_library(modeshaper::modeshaper ALIAS modeshaper)
include(cmake/modeshaperDependencies.cmake)
# The job hash alone, for the engine and the client SDK (one implementation of the canonical
# text; the SDK checks answers against it).
add_library(modeshaper_job_hash STATIC job_hash/job_hash.cc)
target_include_directories(modeshaper_job_hash PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(modeshaper_job_hash PUBLIC nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto
  $<BUILD_INTERFACE:modeshaper_warnings>)
target_include_directories(modeshaper
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
target_link_libraries(modeshaper
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE modeshaper_job_hash PkgConfig::IPOPT NLopt::nlopt modeshaper::suitesparse
    $<BUILD_INTERFACE:modeshaper_warnings>)
set_target_properties(modeshaper PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)

install(TARGETS modeshaper modeshaper_job_hash EXPORT modeshaperTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/modeshaper DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/modeshaper/version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/modeshaper)
install(EXPORT modeshaperTargets NAMESPACE modeshaper::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/modeshaper)
configure_package_config_file(cmake/modeshaperConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/modeshaperConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/modeshaper)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/modeshaperConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/modeshaperConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/modeshaperConfigVersion.cmake
  ${CMAKE_CURRENT_SOURCE_DIR}/cmake/modeshaperDependencies.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/modeshaper)

if(MODESHAPER_BUILD_TESTS)
  file(GLOB MODESHAPER_ENGINE_TESTS CONFIGURE_DEPENDS tests/*_test.cc)
  add_executable(engine_tests ${MODESHAPER_ENGINE_TESTS})
  target_link_libraries(engine_tests PRIVATE modeshaper OpenSSL::Crypto GTest::gtest GTest::gtest_main
    modeshaper_warnings)
  target_include_directories(engine_tests PRIVATE src tests)
  include(GoogleTest)
  gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60)
endif()

if(MODESHAPER_BUILD_BENCHMARKS)
  file(GLOB MODESHAPER_ENGINE_BENCHES CONFIGURE_DEPENDS bench/*_bench.cc)
  add_executable(engine_bench ${MODESHAPER_ENGINE_BENCHES})
  target_link_libraries(engine_bench PRIVATE modeshaper benchmark::benchmark
    benchmark::benchmark_main modeshaper_warnings)
endif()

# The C ABI as a shared library for other languages (the Rust service links this one).
add_library(modeshaper_c SHARED src/core/c_api_export.cc)
target_link_libraries(modeshaper_c PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,modeshaper>" modeshaper_warnings)
target_include_directories(modeshaper_c PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(modeshaper_c PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
install(TARGETS modeshaper_c EXPORT modeshaperTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
