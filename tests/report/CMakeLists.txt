# The report library (Catch2) and the report opened in headless Chromium (a Python script; exit 77,
# CTest's skip, when chromium is absent).
sinscal_add_test_folder(report LIBS sinscal_report)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME "report: three reports in headless Chromium"
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_report_browser.py $<TARGET_FILE:sinscal> ${PROJECT_SOURCE_DIR})
  set_tests_properties("report: three reports in headless Chromium" PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 LABELS slow)
endif()
