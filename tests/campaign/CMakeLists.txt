sinscal_add_test_folder(campaign LIBS sinscal_campaign sinscal_filter sinscal_simulator)

# The simulated campaign of docs/campaign.md: 11 runs of short.json (ramped turns), the fit against the
# truth (scripts/campaign_simulation.py --check). Its output folder is the notebook test's data.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(SINSCAL_CAMPAIGN_DATA ${CMAKE_CURRENT_BINARY_DIR}/simulated CACHE INTERNAL "the simulated campaign's folder")
  add_test(NAME "campaign: simulated campaign of 11 runs"
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/campaign_simulation.py --exe $<TARGET_FILE:sinscal>
      --sequence ${PROJECT_SOURCE_DIR}/data/sequences/short.json --out ${SINSCAL_CAMPAIGN_DATA} --check)
  set_tests_properties("campaign: simulated campaign of 11 runs" PROPERTIES TIMEOUT 900
    FIXTURES_SETUP campaign_simulated)
endif()
