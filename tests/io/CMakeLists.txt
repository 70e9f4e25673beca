sinscal_add_test_folder(io LIBS sinscal_io)
# test_csv.cpp checks the readers' number conversion (io/include/sinscal/io/detail/csv_number.hpp).
target_link_libraries(tests_io PRIVATE FastFloat::fast_float)
