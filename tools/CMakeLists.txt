add_subdirectory(rehab)
