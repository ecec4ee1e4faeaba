# The design server's DDS shim: a shared library with a C ABI that the Rust host links
# (service/modeshaperd/build.rs finds it in this build tree). CMake knows nothing of cargo.
add_library(modeshaper_bus SHARED server_bus.cc)
target_include_directories(modeshaper_bus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(modeshaper_bus PRIVATE modeshaper_bus_types modeshaper_warnings)
set_target_properties(modeshaper_bus PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
install(TARGETS modeshaper_bus LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
