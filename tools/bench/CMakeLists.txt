# Benchmark programs (docs/BENCHMARKS.md): the raw DDS hop with the rig's profiles, and its statistics.
add_library(rehab_latency_stats STATIC latency_stats.cpp)
target_include_directories(rehab_latency_stats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rehab_latency_stats PRIVATE rehab_warnings)

# dds_cli.cpp gives it the DDS options of the rehab tools (domain, profiles, and what deployments add).
add_executable(rehab-dds-pingpong dds_pingpong.cpp ${PROJECT_SOURCE_DIR}/tools/rehab/dds_cli.cpp)
target_include_directories(rehab-dds-pingpong PRIVATE ${PROJECT_SOURCE_DIR}/tools/rehab)
target_compile_definitions(rehab-dds-pingpong
                           PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config"
                                   REHAB_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(rehab-dds-pingpong PRIVATE rehab_latency_stats rehab::components_runtime rehab::io
                                                 rehab_mapper_component CLI11::CLI11 rehab_warnings)

# The CiA 402 drives' benchmark (cia402_sync.sh): setpoints to rehab-actuator-bridge, figures from the
# reference drive's CAN trace (SYNC jitter, setpoint -> RPDO, the stop after a silent drive).
add_library(rehab_cia402_trace_stats STATIC cia402_trace_stats.cpp)
target_include_directories(rehab_cia402_trace_stats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rehab_cia402_trace_stats PUBLIC rehab_latency_stats rehab::core PRIVATE rehab_warnings)
add_executable(rehab-bench-cia402 cia402_bench.cpp ${PROJECT_SOURCE_DIR}/tools/rehab/dds_cli.cpp)
target_include_directories(rehab-bench-cia402 PRIVATE ${PROJECT_SOURCE_DIR}/tools/rehab)
target_compile_definitions(rehab-bench-cia402
                           PRIVATE REHAB_COMPONENTS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/components/config")
target_link_libraries(rehab-bench-cia402 PRIVATE rehab_cia402_trace_stats rehab::cia402
                                                 rehab::components_runtime CLI11::CLI11 rehab_warnings)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_latency_stats_tests unit SOURCES test/latency_stats_test.cpp LIBS rehab_latency_stats)
  rehab_add_test(rehab_cia402_trace_stats_tests unit SOURCES test/cia402_trace_stats_test.cpp
    LIBS rehab_cia402_trace_stats)
endif()

# The core's costs with Google Benchmark (Debian's libbenchmark-dev): mapper per sample and per cycle end,
# calibration at population scale.
find_package(benchmark REQUIRED)
add_library(rehab_bench_population STATIC population.cpp)
target_include_directories(rehab_bench_population PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rehab_bench_population PUBLIC rehab::core PRIVATE rehab_warnings)
add_executable(rehab-bench-core core_bench.cpp)
target_compile_definitions(rehab-bench-core PRIVATE REHAB_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(rehab-bench-core PRIVATE rehab_bench_population rehab_latency_stats rehab::calibration
                                               rehab::io benchmark::benchmark rehab_warnings)
add_executable(rehab-bench-report bench_report.cpp)
target_link_libraries(rehab-bench-report PRIVATE rehab::report CLI11::CLI11 nlohmann_json::nlohmann_json
                                                 rehab_warnings)
target_compile_definitions(rehab-bench-report PRIVATE REHAB_BENCH_FINDINGS="${CMAKE_CURRENT_SOURCE_DIR}/findings.md")

# The IMU orientation fusion's cost per sample, 6D, 9D and three segments (docs/IMU.md).
add_executable(rehab-bench-imu imu_bench.cpp)
target_compile_definitions(rehab-bench-imu PRIVATE REHAB_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(rehab-bench-imu PRIVATE rehab::imu_fusion rehab::io_broad benchmark::benchmark rehab_warnings)
