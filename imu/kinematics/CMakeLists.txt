# rehab_imu_arm: the arm (and leg) from wearable IMUs, pure numerics (Eigen, no I/O): synthetic IMU streams
# from skeleton walks, sensor-to-segment calibration, joint angles by the importers' definitions.
add_library(rehab_imu_arm
  src/imu_types.cpp
  src/orientation_source.cpp
  src/synth.cpp
  src/sensor_calibration.cpp
  src/imu_angles.cpp
  src/imu_angles_online.cpp
  src/heading_drift.cpp
  src/imu_msg_cdr.cpp
  src/loop_motion.cpp
)
add_library(rehab::imu_arm ALIAS rehab_imu_arm)
target_include_directories(rehab_imu_arm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rehab_imu_arm PUBLIC rehab::core rehab::imu_fusion Eigen3::Eigen PRIVATE rehab_warnings)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_imu_arm_tests unit
    SOURCES test/orientation_source_test.cpp test/synth_test.cpp test/sensor_calibration_test.cpp
            test/imu_angles_test.cpp test/imu_msg_cdr_test.cpp
            test/loop_motion_test.cpp
            test/imu_angles_online_test.cpp test/heading_drift_test.cpp
    LIBS rehab::imu_arm rehab::io)
  # Every bundled BVH walk: synthesise, calibrate, angles; prints the accuracy table (docs/IMU.md).
  rehab_add_test(rehab_imu_arm_accuracy integration
    SOURCES test/imu_accuracy_test.cpp
    LIBS rehab::imu_arm rehab::io)
endif()
