# Safe sets (CGAL polygons with holes). CGAL headers are used only in these .cpp files.
add_library(diffeocert_geometry STATIC
  edge_grid.cpp
  erosion.cpp
  occupancy_map.cpp
  geodesic.cpp
  safe_set.cpp
  safe_set_io.cpp
  predicates.cpp
)
target_include_directories(diffeocert_geometry PUBLIC
  $<BUILD_INTERFACE:${DIFFEOCERT_INCLUDE_ROOT}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeocert_geometry
  PUBLIC diffeocert_core Eigen3::Eigen
  PRIVATE CGAL::CGAL nlohmann_json::nlohmann_json yaml-cpp PNG::PNG)
