# C++ parts of the service (issue 6): the server's DDS shim and the simulated plant. The Rust
# host (modeshaperd) is built by cargo and links the shim from this build tree.
add_subdirectory(bus)
add_subdirectory(plant)

# Benchmarks of the service against a bare Fast DDS request/reply pair, and the plant's state
# stream as received (service/bench/run.sh runs a private server and plant).
add_executable(service_bench bench/service_bench.cc)
target_link_libraries(service_bench PRIVATE modeshaper_sdk modeshaper_bus_types modeshaper_warnings)
