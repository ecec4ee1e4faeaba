# The Cyclone DDS interoperability client (issue 6), a project of its own so that the main
# build never needs Cyclone: tests/e2e/run.sh configures it into $BUILD/tests/e2e-cyclone.
# Types come from the same IDL the Fast DDS side compiles; Cyclone's idlc generates C.
cmake_minimum_required(VERSION 3.25)
project(modeshaper_cyclone_interop LANGUAGES C)

find_package(CycloneDDS REQUIRED)

# NO_TYPE_INFO: Cyclone 0.10 would otherwise announce XTypes type information and compare it
# with what Fast DDS 2.9 announces (Fast DDS' -typeobject TypeObjects, hashed differently);
# without it both sides match on the type name, and the @final XCDR1 layout is the same.
idlc_generate(TARGET modeshaper_bus_cyclone FILES ${CMAKE_CURRENT_SOURCE_DIR}/../../../idl/modeshaper_bus.idl
  NO_TYPE_INFO DEFAULT_EXTENSIBILITY final)

add_executable(cyclone_client cyclone_client.c)
set_property(TARGET cyclone_client PROPERTY C_STANDARD 11)
target_compile_definitions(cyclone_client PRIVATE _GNU_SOURCE)
target_compile_options(cyclone_client PRIVATE -Wall -Wextra -Werror)
target_link_libraries(cyclone_client PRIVATE modeshaper_bus_cyclone CycloneDDS::ddsc)
