add_subdirectory(cli_usage)
add_subdirectory(report)
add_subdirectory(rehab)
