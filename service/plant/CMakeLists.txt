# The simulated plant (issue 6): C++ because both its numerics (Eigen, SUNDIALS CVODE, the
# engine's plant models) and its bus (Fast DDS) are C++.
find_package(SUNDIALS REQUIRED CONFIG)

add_library(modeshaper_plant_model STATIC plant_model.cc)
target_include_directories(modeshaper_plant_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(modeshaper_plant_model PUBLIC modeshaper PRIVATE SUNDIALS::cvode_shared
  SUNDIALS::nvecserial_shared SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared modeshaper_warnings)

add_executable(modeshaper_plant plant_main.cc)
set_target_properties(modeshaper_plant PROPERTIES OUTPUT_NAME modeshaper-plant)
target_link_libraries(modeshaper_plant PRIVATE modeshaper_plant_model modeshaper_bus_types modeshaper_warnings)
install(TARGETS modeshaper_plant RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(MODESHAPER_BUILD_TESTS)
  add_executable(plant_tests tests/plant_model_test.cc)
  target_link_libraries(plant_tests PRIVATE modeshaper_plant_model GTest::gtest GTest::gtest_main modeshaper_warnings)
  include(GoogleTest)
  gtest_discover_tests(plant_tests DISCOVERY_TIMEOUT 60)
endif()
