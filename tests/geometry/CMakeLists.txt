diffeocert_add_test(geometry_tests
  SOURCES safe_set_test.cpp safe_set_io_test.cpp safe_set_fuzz_test.cpp geodesic_test.cpp edge_grid_test.cpp occupancy_map_test.cpp erosion_test.cpp
  LIBS diffeocert_geometry diffeocert_scale_inputs CGAL::CGAL)
