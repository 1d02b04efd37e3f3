# End-to-end tests of the `rehab` binary on the bundled data (label: integration).
rehab_add_test(rehab_cli_tests integration SOURCES cli_test.cpp LIBS rehab::io nlohmann_json::nlohmann_json)
add_dependencies(rehab_cli_tests rehab)
