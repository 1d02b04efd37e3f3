# rehab::bag: rosbag2-compatible SQLite3 bags (docs/FORMATS.md "Bags"): storage and the sequence audit,
# the rig's topic types as CDR bytes, and the Trial of a session bag.
find_package(SQLite3 REQUIRED)

# The storage (bag.cpp: SQLite + metadata.yaml) needs no DDS: a library of its own for its fuzz targets.
add_library(rehab_bag_store STATIC src/bag.cpp)
target_include_directories(rehab_bag_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rehab_bag_store PUBLIC rehab::core PRIVATE SQLite::SQLite3 yaml-cpp rehab_warnings)

add_library(rehab_bag STATIC src/audit.cpp src/rig_bag.cpp)
add_library(rehab::bag ALIAS rehab_bag)
target_include_directories(rehab_bag PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rehab_bag PUBLIC rehab_bag_store rehab::components_runtime rehab::core
                                PRIVATE SQLite::SQLite3 yaml-cpp rehab_warnings)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_bag_tests unit SOURCES test/bag_test.cpp LIBS rehab::bag SQLite::SQLite3 rehab::io)
endif()
