# The bench's numbering (hmcl/bench_layout.hpp): Eigen-free, so that the HAL
# and the boards' data use it without the control code.
add_library(hmcl_layout INTERFACE)
add_library(hmcl::layout ALIAS hmcl_layout)
target_include_directories(hmcl_layout INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(hmcl_layout INTERFACE cxx_std_20)

# Header-only core: discrete bench model, estimator, controller, codec.
add_library(hmcl_core INTERFACE)
add_library(hmcl::core ALIAS hmcl_core)
target_include_directories(hmcl_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_core INTERFACE hmcl::layout Eigen3::Eigen hmcl::warnings hmcl::fp)
target_compile_features(hmcl_core INTERFACE cxx_std_20)
# EIGEN_NO_MALLOC: any heap request from Eigen asserts (checked in Debug builds).
# EIGEN_DONT_VECTORIZE: x86 SIMD would reorder sums in reductions; the M7 has
# no SIMD, so both sides must use Eigen's scalar paths to give the same bits.
target_compile_definitions(hmcl_core INTERFACE
  EIGEN_NO_MALLOC EIGEN_DONT_VECTORIZE EIGEN_NO_IO EIGEN_MPL2_ONLY)
