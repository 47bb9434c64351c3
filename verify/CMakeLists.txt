# Certificates and worst-case searches. Ipopt (its C interface, opened on
# first use: ipopt_c.cpp) and NLopt headers stay in the .cpp files that use
# them; CGAL stays behind geometry/.
add_library(diffeocert_verify STATIC
  boundary_clearance.cpp
  branch_and_bound_engine.cpp
  exact_sweep_engine.cpp
  map_enclosure.cpp
  methods.cpp
  clearance_engine.cpp
  exact_sweep_clearance_engine.cpp
  branch_and_bound_clearance_engine.cpp
  search_clearance_engine.cpp
  constants_engine_regions.cpp
  constants_engine_shear.cpp
  certificate.cpp
  certified_set.cpp
  gradient_flow.cpp
  moving_goal.cpp
  certificate_parts.cpp
  claim_checks.cpp
  data_check.cpp
  coverage.cpp
  local_constants.cpp
  region_enumeration.cpp
  flip_sets.cpp
  jacobian_product_bounds.cpp
  linear_regions.cpp
  region_finisher.cpp
  region_image.cpp
  region_sampling.cpp
  region_tiling.cpp
  area_bounds.cpp
  convex_cell.cpp
  relu_sweep.cpp
  sphere_world_certificate.cpp
  weight_error.cpp
  worst_case_search.cpp
  ipopt_c.cpp
)
target_include_directories(diffeocert_verify PUBLIC
  $<BUILD_INTERFACE:${DIFFEOCERT_INCLUDE_ROOT}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeocert_verify
  PUBLIC diffeocert_planner diffeocert_core diffeocert_geometry Eigen3::Eigen
  PRIVATE TBB::tbb NLopt::nlopt)
# Ipopt: headers only, opened on first use (cmake/RuntimeLibraries.cmake).
target_include_directories(diffeocert_verify PRIVATE ${IPOPT_INCLUDE_DIRS})
