# Executes one notebook headless and checks that it wrote its figures as PNG files and shows them inline.
#   cmake -DJUPYTER=... -DNOTEBOOK=x.ipynb -DOUT_DIR=dir -DNAME=x -DSINSCAL_EXE=exe -DSINSCAL_PYTHON=dir
#         -DFIGURES=a.png,b.png -P run_notebook.cmake
if(NOT JUPYTER OR JUPYTER MATCHES "NOTFOUND$")
  message(FATAL_ERROR "jupyter not found: the notebook tests need Jupyter and the Python packages of "
    "scripts/quickstart.sh (Debian: jupyter-nbconvert python3-ipykernel python3-matplotlib python3-numpy "
    "python3-pandas); install them and re-run cmake")
endif()

set(folder ${OUT_DIR}/${NAME})
file(REMOVE_RECURSE ${folder})
file(MAKE_DIRECTORY ${folder})
set(ENV{SINSCAL_EXE} ${SINSCAL_EXE})
set(ENV{SINSCAL_PYTHON} ${SINSCAL_PYTHON})
set(ENV{SINSCAL_NOTEBOOK_OUT} ${OUT_DIR})
set(ENV{MPLBACKEND} Agg)

string(TIMESTAMP started "%s")
execute_process(
  COMMAND ${JUPYTER} nbconvert --to notebook --execute ${NOTEBOOK}
          --output-dir ${folder} --output ${NAME}.executed.ipynb
          --ExecutePreprocessor.timeout=300 --ExecutePreprocessor.kernel_name=python3
  RESULT_VARIABLE status
  OUTPUT_VARIABLE output
  ERROR_VARIABLE errors)
string(TIMESTAMP finished "%s")
math(EXPR seconds "${finished} - ${started}")
if(NOT status EQUAL 0)
  message(FATAL_ERROR "jupyter nbconvert --execute ${NOTEBOOK} failed (${status}):\n${output}\n${errors}")
endif()

string(REPLACE "," ";" figures "${FIGURES}")
foreach(figure ${figures})
  set(path ${folder}/${figure})
  if(NOT EXISTS ${path})
    message(FATAL_ERROR "${NOTEBOOK} ran but did not write the figure ${path}")
  endif()
  file(SIZE ${path} size)
  file(READ ${path} magic LIMIT 8 HEX)
  if(size LESS 1000 OR NOT magic STREQUAL "89504e470d0a1a0a")
    message(FATAL_ERROR "${path} is not a PNG image (${size} bytes, starts with ${magic})")
  endif()
endforeach()
# The figures are shown in the notebook too: the executed notebook has an image output for each.
file(READ ${folder}/${NAME}.executed.ipynb executed)
string(REGEX MATCHALL "\"image/png\"" images "${executed}")
list(LENGTH images image_count)
list(LENGTH figures figure_count)
if(image_count LESS figure_count)
  message(FATAL_ERROR "${NOTEBOOK} saved ${figure_count} figures but shows ${image_count} inline")
endif()
message(STATUS "${NAME}: ran in ${seconds} s, figures ${FIGURES} in ${folder}")
