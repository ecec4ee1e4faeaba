# C++ client SDK over Fast DDS (issue 6).
add_library(modeshaper_sdk STATIC src/client.cc src/plant.cc src/spec.cc)
target_include_directories(modeshaper_sdk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(modeshaper_sdk PUBLIC nlohmann_json::nlohmann_json PRIVATE modeshaper_bus_types
  modeshaper_job_hash modeshaper_warnings)

if(MODESHAPER_BUILD_TESTS)
  add_executable(sdk_tests tests/client_test.cc tests/answer_test.cc tests/restart_test.cc)
  # The service's bus shim plays the server in answer_test.cc and restart_test.cc.
  target_link_libraries(sdk_tests PRIVATE modeshaper_sdk modeshaper_job_hash modeshaper_bus GTest::gtest
    GTest::gtest_main modeshaper_warnings)
  include(GoogleTest)
  gtest_discover_tests(sdk_tests DISCOVERY_TIMEOUT 60)
endif()
