# The notebooks of notebooks/ run top to bottom headless (jupyter nbconvert --execute) on data they
# generate with the Python module sinscal (build/python) or the executable, and must produce their
# figures (docs/notebooks.md). CI installs Jupyter (scripts/quickstart.sh), so a missing jupyter
# fails these tests; it does not skip them (nor does a missing module: the notebooks say how to build it).
find_program(SINSCAL_JUPYTER jupyter DOC "jupyter (Debian: jupyter-nbconvert python3-ipykernel)")

set(notebook_dir ${PROJECT_SOURCE_DIR}/notebooks)
set(notebook_out ${CMAKE_CURRENT_BINARY_DIR}/out)

# sinscal_add_notebook_test(NAME FIGURES png...): the test "notebooks: NAME".
function(sinscal_add_notebook_test name)
  cmake_parse_arguments(ARG "" "" "FIGURES" ${ARGN})
  string(REPLACE ";" "," figures "${ARG_FIGURES}")
  add_test(NAME "notebooks: ${name}"
    COMMAND ${CMAKE_COMMAND}
      -DJUPYTER=${SINSCAL_JUPYTER}
      -DNOTEBOOK=${notebook_dir}/${name}.ipynb
      -DOUT_DIR=${notebook_out}
      -DNAME=${name}
      -DSINSCAL_EXE=$<TARGET_FILE:sinscal>
      -DSINSCAL_PYTHON=${PROJECT_BINARY_DIR}/python
      -DFIGURES=${figures}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_notebook.cmake)
  set_tests_properties("notebooks: ${name}" PROPERTIES TIMEOUT 600 LABELS notebooks)
endfunction()

sinscal_add_notebook_test(covariance_convergence FIGURES sigma_convergence.png estimates.png normalised_errors.png)
sinscal_add_notebook_test(decomposition FIGURES decomposition.png decomposition_norms.png)
sinscal_add_notebook_test(navigation_errors FIGURES navigation_errors.png navigation_peaks.png)
sinscal_add_notebook_test(observability FIGURES singular_values.png predicted_sigma.png)
sinscal_add_notebook_test(allan_deviation FIGURES allan_gyro.png allan_accelerometer.png)
sinscal_add_notebook_test(design FIGURES design_frontier.png design_sigma.png)
# The campaign notebook plots the simulated campaign of tests/campaign (its fixture).
sinscal_add_notebook_test(campaign FIGURES campaign_parameters.png campaign_consistency.png)
set_tests_properties("notebooks: campaign" PROPERTIES FIXTURES_REQUIRED campaign_simulated
  ENVIRONMENT "SINSCAL_CAMPAIGN=${SINSCAL_CAMPAIGN_DATA}")

# The committed notebooks carry no outputs (a test of the repository, not of a run).
add_test(NAME "notebooks: committed without outputs"
  COMMAND ${CMAKE_COMMAND} -DNOTEBOOK_DIR=${notebook_dir} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_stripped.cmake)
set_tests_properties("notebooks: committed without outputs" PROPERTIES LABELS notebooks)
