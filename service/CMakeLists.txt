# C++ parts of the service (issue 6): the server's DDS shim and the simulated plant. The Rust
# host (modeshaperd) is built by cargo and links the shim from this build tree.
add_subdirectory(bus)
add_subdirectory(plant)
