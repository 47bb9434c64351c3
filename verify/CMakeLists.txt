# Certificates and worst-case searches. Ipopt and NLopt headers stay in
# worst_case_search.cpp; CGAL stays behind geometry/.
add_library(diffeocert_verify STATIC
  boundary_clearance.cpp
  branch_and_bound_engine.cpp
  exact_sweep_engine.cpp
  map_enclosure.cpp
  methods.cpp
  certificate.cpp
  certified_set.cpp
  gradient_flow.cpp
  moving_goal.cpp
  data_check.cpp
  coverage.cpp
  local_constants.cpp
  region_enumeration.cpp
  convex_cell.cpp
  relu_sweep.cpp
  weight_error.cpp
  worst_case_search.cpp
)
target_include_directories(diffeocert_verify PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/diffeocert>)
target_link_libraries(diffeocert_verify
  PUBLIC diffeocert_core diffeocert_geometry Eigen3::Eigen
  PRIVATE TBB::tbb NLopt::nlopt PkgConfig::IPOPT)
