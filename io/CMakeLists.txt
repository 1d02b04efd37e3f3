add_library(rehab_io
  src/load.cpp
  src/csv.cpp
  src/c3d.cpp
  src/bvh.cpp
  src/asf_amc.cpp
  src/sha256.cpp
  src/model_yaml.cpp
)
add_library(rehab::io ALIAS rehab_io)
target_include_directories(rehab_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# SHA-256 of provenance inputs with OpenSSL's EVP (libssl-dev, needed for DDS-Security anyway).
find_package(OpenSSL 3 REQUIRED)
target_link_libraries(rehab_io PUBLIC rehab::core PRIVATE yaml-cpp OpenSSL::Crypto rehab_warnings)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_io_tests unit
    SOURCES test/csv_test.cpp test/c3d_test.cpp test/bvh_test.cpp test/asf_amc_test.cpp
            test/sha256_test.cpp test/model_yaml_test.cpp test/plug_in_gait_angles_test.cpp
            test/mirror_side_test.cpp
    LIBS rehab::io rehab::calibration)
endif()

# BROAD's HDF5 layout (IMU + optical ground truth) for `rehab imu benchmark`: its own library, so only what
# reads IMU recordings links HDF5 (libhdf5-dev, tools/rig).
enable_language(C)  # FindHDF5 probes its C library with a C compile
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(rehab_io_broad src/broad_hdf5.cpp)
add_library(rehab::io_broad ALIAS rehab_io_broad)
target_include_directories(rehab_io_broad PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(rehab_io_broad SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(rehab_io_broad PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(rehab_io_broad PUBLIC rehab::imu_fusion PRIVATE ${HDF5_C_LIBRARIES} rehab_warnings)
if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_io_broad_tests unit SOURCES test/broad_hdf5_test.cpp
    LIBS rehab::io_broad ${HDF5_C_LIBRARIES})
  target_include_directories(rehab_io_broad_tests SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
endif()

# The qmt toolbox's full-body MAT layout (data/imu/qmt) for `rehab imu import-qmt`: its own library, so only
# what reads MAT files links libmatio (libmatio-dev, tools/rig).
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
add_library(rehab_io_qmt src/qmt_mat.cpp)
add_library(rehab::io_qmt ALIAS rehab_io_qmt)
target_include_directories(rehab_io_qmt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rehab_io_qmt PUBLIC rehab::core Eigen3::Eigen PRIVATE PkgConfig::MATIO rehab_warnings)
if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_io_qmt_tests unit SOURCES test/qmt_mat_test.cpp LIBS rehab::io_qmt PkgConfig::MATIO)
endif()
