# rehab::report: plotted reports (PNG figures with OpenCV drawing, an HTML page, CSV/Markdown tables) from an
# in-memory session: a model, trials and their runs. No file reading: the CLI (or a recorder) loads data.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs freetype)

add_library(rehab_report
  src/plot.cpp
  src/session.cpp
  src/figures.cpp
  src/html.cpp
)
add_library(rehab::report ALIAS rehab_report)
target_include_directories(rehab_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(rehab_report PUBLIC rehab::core opencv_core PRIVATE opencv_imgproc opencv_imgcodecs opencv_freetype
                                                                          rehab_warnings)

if(REHAB_BUILD_TESTS)
  rehab_add_test(rehab_report_plot_tests unit SOURCES test/plot_test.cpp
                 LIBS rehab::report opencv_imgproc opencv_imgcodecs)
  rehab_add_test(rehab_report_self_tests unit SOURCES test/self_report_test.cpp
                 LIBS rehab::report rehab::calibration)
  rehab_add_test(rehab_report_browser_tests integration TIMEOUT 240 SOURCES test/browser_test.cpp
                 LIBS rehab::report opencv_imgcodecs opencv_imgproc)
  add_dependencies(rehab_report_browser_tests rehab)
endif()
