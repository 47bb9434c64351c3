# The reference material of this checkout (bench/bench_support.h); not in any installed header.
add_compile_definitions(DIFFEOCERT_SHARED_DIR="${DIFFEOCERT_SHARED_DIR}")
# Speed goals live here, not in timed tests. Run: build/bench/diffeocert_bench
add_executable(diffeocert_bench bilipnet_bench.cpp certify_bench.cpp local_constants_bench.cpp planner_bench.cpp sphere_world_planner_bench.cpp load_bench.cpp geometry_bench.cpp process_setup_bench.cpp)
target_include_directories(diffeocert_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(diffeocert_bench PRIVATE diffeocert_planner diffeocert_verify diffeocert_geometry diffeocert_scale_inputs diffeocert_core
  TBB::tbb benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(diffeocert_bench PRIVATE DIFFEOCERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The soundness campaign at any size (the CTest suite runs a small one).
if(TARGET diffeocert_campaign)
  add_executable(diffeocert_campaign_main soundness_campaign_main.cpp)
  set_target_properties(diffeocert_campaign_main PROPERTIES OUTPUT_NAME diffeocert_campaign)
  target_link_libraries(diffeocert_campaign_main PRIVATE diffeocert_campaign)
  # --tamper runs the CLI (merges of tampered parts, plans from tampered certificates).
  target_compile_definitions(diffeocert_campaign_main PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>")
  add_dependencies(diffeocert_campaign_main diffeocert)
endif()

# An experiment kept for its negative result (see its header): interval-Jacobian
# branch-and-bound for the local constants.
add_executable(diffeocert_interval_experiment interval_jacobian_experiment.cpp)
target_include_directories(diffeocert_interval_experiment PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(diffeocert_interval_experiment PRIVATE diffeocert_core)
