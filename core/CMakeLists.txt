# rehab::core: the method as pure numerics. No DDS, no file I/O, no clocks: every function is a function
# of its inputs, so the offline evaluator and the DDS mapper compute the same thing.
add_library(rehab_core
  src/trial.cpp
  src/resample.cpp
  src/kinematics.cpp
  src/params.cpp
  src/rate_filter.cpp
  src/segmentation.cpp
  src/features.cpp
  src/fourier.cpp
  src/linear_map.cpp
  src/kmeans.cpp
  src/cycles.cpp
  src/restoration.cpp
  src/online_mapper.cpp
  src/evaluation.cpp
  src/model.cpp
  src/whole_cycle.cpp
  src/neighbour_index.cpp
  src/phase_estimator.cpp
  src/hand_over.cpp
  src/leg_range.cpp
  src/sliding_extrema.cpp
  src/paired_difference.cpp
  src/played_cycles.cpp
  src/baseline_guard.cpp
  src/folds.cpp
)
add_library(rehab::core ALIAS rehab_core)
target_include_directories(rehab_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rehab_core PUBLIC Eigen3::Eigen PRIVATE rehab_warnings)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_core_tests unit
    SOURCES test/trial_test.cpp test/resample_test.cpp test/kinematics_test.cpp test/rate_filter_test.cpp
            test/segmentation_test.cpp test/features_test.cpp test/fourier_test.cpp test/linear_map_test.cpp
            test/kmeans_test.cpp test/phase_estimator_test.cpp test/whole_cycle_test.cpp test/neighbour_index_test.cpp
            test/hand_over_test.cpp test/leg_range_test.cpp
            test/sliding_extrema_test.cpp test/evaluation_test.cpp
            test/paired_difference_test.cpp test/played_cycles_test.cpp test/baseline_guard_test.cpp test/folds_test.cpp
    LIBS rehab::core)
endif()
