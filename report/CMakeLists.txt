# The calibration report (sinscal report: one self-contained HTML page) and the navigation budget
# of a result (sinscal navigate --budget): on top of runs and io. The page's script, style and the
# vendored Chart.js (report/vendor/chart.js, MIT) are compiled into the library (report_assets.cpp,
# generated), so a report loads nothing when it is opened.
sinscal_add_library(sinscal_report PUBLIC_DEPS sinscal_runs)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)   # SHA-256 of the inputs (Debian libssl-dev)
target_link_libraries(sinscal_report PRIVATE OpenSSL::Crypto)

set(report_assets
  chart_js ${CMAKE_CURRENT_SOURCE_DIR}/vendor/chart.js/chart.min.js
  report_js ${CMAKE_CURRENT_SOURCE_DIR}/assets/report.js
  report_css ${CMAKE_CURRENT_SOURCE_DIR}/assets/report.css)
set(generated ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp)
add_custom_command(OUTPUT ${generated}
  COMMAND ${CMAKE_COMMAND} -DOUT=${generated} "-DASSETS=${report_assets}" -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake ${CMAKE_CURRENT_SOURCE_DIR}/vendor/chart.js/chart.min.js
    ${CMAKE_CURRENT_SOURCE_DIR}/assets/report.js ${CMAKE_CURRENT_SOURCE_DIR}/assets/report.css
  COMMENT "Embedding the report's script, style and Chart.js" VERBATIM)
target_sources(sinscal_report PRIVATE ${generated})
