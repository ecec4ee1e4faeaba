# Cross-component tests are registered here by the components that need them.
find_program(MODESHAPER_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(MODESHAPER_SYSTEM_PYTHON)
  add_test(NAME schema_conformance
    COMMAND ${MODESHAPER_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/schema/test_schemas.py)
  set_tests_properties(schema_conformance PROPERTIES
    ENVIRONMENT "MODESHAPER_CLI=$<TARGET_FILE:modeshaper_cli>" TIMEOUT 900)
endif()

# find_package(modeshaper) from an installed tree: a consumer project built and run against it.
add_test(NAME package_consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/run.sh ${CMAKE_BINARY_DIR})
set_tests_properties(package_consumer PROPERTIES TIMEOUT 600)
