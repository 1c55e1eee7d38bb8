# common: errors (InputError with its key path), the log sink, atomic file io, CSV tables and
# matrices, the Matrix Market parser, the seeded Gaussian generator, the version. Knows no other
# room.
mpc_add_room(common)
target_link_libraries(mpc_common PUBLIC Eigen3::Eigen)
target_compile_definitions(mpc_common PUBLIC EIGEN_RUNTIME_NO_MALLOC)
configure_file(version.hpp.in ${CMAKE_BINARY_DIR}/generated/mpc/common/version.hpp @ONLY)
target_include_directories(mpc_common PUBLIC $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>)
