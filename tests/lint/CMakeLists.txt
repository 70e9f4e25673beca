# Issue 26's limit: no function of the production code over 80 lines (clang-tidy's count).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME "lint: no production function over 80 lines"
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_function_size.py ${PROJECT_BINARY_DIR} --limit 80)
set_tests_properties("lint: no production function over 80 lines" PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 LABELS slow
  COST 10000)  # started first: its 3 minutes run beside the other tests, not after them
