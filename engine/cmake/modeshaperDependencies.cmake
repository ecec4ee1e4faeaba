# Private dependencies of the engine library. A static library's private dependencies are part
# of its link interface, so the build and find_package(modeshaper) consumers find them the
# same way, through this one file (installed next to modeshaperConfig.cmake).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(PkgConfig REQUIRED)
if(NOT TARGET PkgConfig::IPOPT)
  pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET GLOBAL ipopt)  # Ipopt backend (optimize, realize)
endif()
find_package(NLopt 2.7 REQUIRED)  # NLopt::nlopt, COBYLA backend
if(NOT TARGET modeshaper::suitesparse)
  # SuiteSparse 5.12 ships no CMake config: SPQR (rank-revealing sparse QR) and UMFPACK
  # (sparse LU) for factorize, wrapped in one imported target.
  find_path(SUITESPARSE_INCLUDE_DIR SuiteSparseQR.hpp PATH_SUFFIXES suitesparse REQUIRED)
  add_library(modeshaper::suitesparse INTERFACE IMPORTED GLOBAL)
  target_include_directories(modeshaper::suitesparse INTERFACE ${SUITESPARSE_INCLUDE_DIR})
  foreach(lib spqr umfpack cholmod amd colamd suitesparseconfig)
    find_library(SUITESPARSE_${lib}_LIBRARY ${lib} REQUIRED)
    target_link_libraries(modeshaper::suitesparse INTERFACE ${SUITESPARSE_${lib}_LIBRARY})
  endforeach()
endif()
