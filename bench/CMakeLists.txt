# Speed goals live here, not in timed tests. Run: build/bench/diffeocert_bench
add_executable(diffeocert_bench bilipnet_bench.cpp certify_bench.cpp local_constants_bench.cpp planner_bench.cpp)
target_include_directories(diffeocert_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(diffeocert_bench PRIVATE diffeocert_verify diffeocert_geometry diffeocert_core
  TBB::tbb benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(diffeocert_bench PRIVATE DIFFEOCERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
