# Fuzzing every parser (docs/RELIABILITY.md § Bad input). The bodies are plain C++, built by every build; the
# regression test runs each committed finding (regressions/<body>/) through them. With -DREHAB_FUZZ=ON
# (clang; `tools/rig fuzz`, and `tools/rig test` in build-fuzz/) each body is also a libFuzzer target
# rehab_fuzz_<body>, and a CTest case fuzz.<body> (label fuzz) that is deterministic (ci_fuzz.sh): it replays
# the seeds and committed findings, then explores a fixed number of runs from a fixed seed. The random
# exploration that finds new bugs is `tools/rig fuzz` (docs/RELIABILITY.md "Fuzzing").
add_library(rehab_fuzz_bodies STATIC fuzz_bodies.cpp trial_fuzz.cpp config_fuzz.cpp bag_fuzz.cpp mvn_fuzz.cpp
                              can_fuzz.cpp imu_bag_fuzz.cpp)
target_include_directories(rehab_fuzz_bodies PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                             PRIVATE ${PROJECT_SOURCE_DIR}/components/udp/test)
target_link_libraries(rehab_fuzz_bodies PUBLIC rehab::io rehab_params rehab_launch_file rehab_bag_store
                                               rehab_udp_datagram rehab::mvn rehab_canopen rehab::imu_arm PRIVATE rehab_warnings)
target_compile_definitions(rehab_fuzz_bodies PRIVATE REHAB_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

set(REHAB_FUZZ_BODIES c3d bvh asf_amc csv model_yaml params_yaml launch_yaml bag_metadata bag_database
                      bag_mcap udp_datagram mvn_datagram can_frames imu_bag)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_fuzz_regression_tests unit SOURCES fuzz_regression_test.cpp imu_bag_fuzz_test.cpp
                 LIBS rehab_fuzz_bodies)
  target_compile_definitions(rehab_fuzz_regression_tests
                             PRIVATE REHAB_FUZZ_REGRESSIONS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
endif()

if(REHAB_FUZZ)
  # The fixed-seed exploration of each fuzz.<body> case: bounded by runs (the same inputs every time), sized
  # so that the label takes about a minute on 2 shared cores (docs/RELIABILITY.md has the measured times).
  set(REHAB_FUZZ_CI_SEED 1 CACHE STRING "libFuzzer -seed of the fuzz.<body> CTest cases")
  set(REHAB_FUZZ_CI_RUNS 2000 CACHE STRING "libFuzzer -runs of each fuzz.<body> CTest case (see below)")
  # Per target, from the rates measured on the 2 shared cores (docs/RELIABILITY.md): a few CPU seconds each.
  set(REHAB_FUZZ_CI_RUNS_udp_datagram 50000)
  set(REHAB_FUZZ_CI_RUNS_csv 5000)
  set(REHAB_FUZZ_CI_RUNS_params_yaml 5000)
  set(REHAB_FUZZ_CI_RUNS_bvh 5000)
  set(REHAB_FUZZ_CI_RUNS_launch_yaml 3000)
  set(REHAB_FUZZ_CI_RUNS_bag_database 1000)
  set(REHAB_FUZZ_CI_RUNS_model_yaml 300)
  set(REHAB_FUZZ_CI_RUNS_imu_bag 500)  # reindex + read + filters per input: like bag_database
  set(fuzz_dir ${PROJECT_BINARY_DIR}/fuzz)
  # The seeds are made from data/ at build time (small cuts of the real files), never committed.
  add_executable(rehab_fuzz_seeds make_seeds.cpp)
  target_link_libraries(rehab_fuzz_seeds PRIVATE rehab_fuzz_bodies rehab::calibration rehab_warnings)
  add_custom_command(OUTPUT ${fuzz_dir}/seeds/stamp
                     COMMAND ${CMAKE_COMMAND} -E rm -rf ${fuzz_dir}/seeds
                     COMMAND rehab_fuzz_seeds ${fuzz_dir}/seeds ${PROJECT_SOURCE_DIR}
                     COMMAND ${CMAKE_COMMAND} -E touch ${fuzz_dir}/seeds/stamp
                     DEPENDS rehab_fuzz_seeds
                     COMMENT "Fuzz seeds from data/ into ${fuzz_dir}/seeds")
  add_custom_target(rehab_fuzz_targets ALL DEPENDS ${fuzz_dir}/seeds/stamp)
  foreach(body IN LISTS REHAB_FUZZ_BODIES)
    add_executable(rehab_fuzz_${body} fuzz_main.cpp)
    target_compile_definitions(rehab_fuzz_${body} PRIVATE REHAB_FUZZ_BODY="${body}")
    target_link_libraries(rehab_fuzz_${body} PRIVATE rehab_fuzz_bodies rehab_warnings)
    target_link_options(rehab_fuzz_${body} PRIVATE -fsanitize=fuzzer)
    set_target_properties(rehab_fuzz_${body} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${fuzz_dir})
    add_dependencies(rehab_fuzz_targets rehab_fuzz_${body})
    # tools/rig fuzz keeps what the random exploration finds new in corpus/<body>; ci/<body> is the scratch
    # corpus of the deterministic case, emptied before each run.
    file(MAKE_DIRECTORY ${fuzz_dir}/corpus/${body} ${fuzz_dir}/findings/${body})
    set(runs ${REHAB_FUZZ_CI_RUNS})
    if(DEFINED REHAB_FUZZ_CI_RUNS_${body})
      set(runs ${REHAB_FUZZ_CI_RUNS_${body}})
    endif()
    add_test(NAME fuzz.${body}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ci_fuzz.sh $<TARGET_FILE:rehab_fuzz_${body}> ${REHAB_FUZZ_CI_SEED}
                     ${runs} ${fuzz_dir}/ci/${body} ${fuzz_dir}/findings/${body} ${fuzz_dir}/seeds/${body}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${body}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(fuzz.${body} PROPERTIES LABELS fuzz TIMEOUT 120)
  endforeach()
endif()
