# Bus types (issue 6): fastddsgen turns modeshaper_bus.idl into C++ at build time (the
# generated code is never committed), plus the little glue every bus participant shares:
# topic names, profile loading (file or the embedded deploy/fastdds/modeshaper.xml).
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(MS_IDL ${CMAKE_CURRENT_SOURCE_DIR}/modeshaper_bus.idl)
set(MS_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(MS_IDL_GENERATED
  ${MS_IDL_OUT}/modeshaper_bus.h ${MS_IDL_OUT}/modeshaper_bus.cxx
  ${MS_IDL_OUT}/modeshaper_busPubSubTypes.h ${MS_IDL_OUT}/modeshaper_busPubSubTypes.cxx
  ${MS_IDL_OUT}/modeshaper_busTypeObject.h ${MS_IDL_OUT}/modeshaper_busTypeObject.cxx)
add_custom_command(OUTPUT ${MS_IDL_GENERATED}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MS_IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -typeobject -d ${MS_IDL_OUT} ${MS_IDL}
  COMMAND ${CMAKE_COMMAND} -DFILE=${MS_IDL_OUT}/modeshaper_busTypeObject.cxx
          -P ${CMAKE_CURRENT_SOURCE_DIR}/register_once.cmake
  DEPENDS ${MS_IDL} ${CMAKE_CURRENT_SOURCE_DIR}/register_once.cmake
  COMMENT "fastddsgen modeshaper_bus.idl"
  VERBATIM)

set(MS_PROFILES_XML ${PROJECT_SOURCE_DIR}/deploy/fastdds/modeshaper.xml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${MS_PROFILES_XML})
file(READ ${MS_PROFILES_XML} MS_PROFILES_XML_TEXT)
configure_file(cpp/embedded_profiles.cc.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_profiles.cc @ONLY)

add_library(modeshaper_bus_idl STATIC ${MS_IDL_GENERATED})
target_include_directories(modeshaper_bus_idl PUBLIC ${MS_IDL_OUT})
target_link_libraries(modeshaper_bus_idl PUBLIC fastcdr fastrtps)

# -typeobject: content filters (DDS-SQL on target / client_id) need the types' TypeObjects.
# The glue gets the project's warning set; the generated code above is not ours to warn about.
add_library(modeshaper_bus_types STATIC cpp/bus_common.cc ${CMAKE_CURRENT_BINARY_DIR}/embedded_profiles.cc)
target_include_directories(modeshaper_bus_types PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp)
target_link_libraries(modeshaper_bus_types PUBLIC modeshaper_bus_idl PRIVATE modeshaper_warnings)

if(MODESHAPER_BUILD_TESTS)
  add_executable(bus_types_tests tests/client_filter_test.cc)
  target_link_libraries(bus_types_tests PRIVATE modeshaper_bus_types GTest::gtest GTest::gtest_main modeshaper_warnings)
  include(GoogleTest)
  gtest_discover_tests(bus_types_tests DISCOVERY_TIMEOUT 60)
endif()
