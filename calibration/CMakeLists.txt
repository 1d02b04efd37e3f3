add_library(rehab_calibration src/calibrate.cpp src/blend.cpp)
add_library(rehab::calibration ALIAS rehab_calibration)
target_include_directories(rehab_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rehab_calibration PUBLIC rehab::core PRIVATE rehab_warnings)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_calibration_tests unit SOURCES test/calibrate_test.cpp test/online_mapper_test.cpp test/robustness_test.cpp
                 test/baseline_guard_calibration_test.cpp test/blend_test.cpp
                 LIBS rehab::calibration rehab::io)
  # Its own program: it replaces the global operator new to count allocations.
  rehab_add_test(rehab_mapper_alloc_tests unit SOURCES test/online_mapper_alloc_test.cpp
                 LIBS rehab::calibration rehab::io)
  target_include_directories(rehab_mapper_alloc_tests PRIVATE ${PROJECT_SOURCE_DIR}/tools/bench)
endif()
