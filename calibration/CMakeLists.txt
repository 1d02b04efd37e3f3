add_library(rehab_calibration src/calibrate.cpp)
add_library(rehab::calibration ALIAS rehab_calibration)
target_include_directories(rehab_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rehab_calibration PUBLIC rehab::core PRIVATE rehab_warnings)
