# Simulates 40 s of treadmill walking at 4 km/h and runs it through `kinfuse run` with the
# 7-segment topology; checks that both commands succeed and the estimates cover every sample.
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${KINFUSE} simulate --condition treadmill --speed-kmh 4 --minutes 0.67
                        --seed 3 --trial walk --out ${WORK}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "kinfuse simulate failed (${rc})")
endif()
execute_process(COMMAND ${KINFUSE} run --config ${CONFIG} --recording ${WORK}/walk.csv
                        --out ${WORK}/est/walk --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "kinfuse run failed on the simulated recording (${rc})")
endif()
foreach(f walk_estimates.csv walk.mot walk.sto)
  if(NOT EXISTS ${WORK}/est/${f})
    message(FATAL_ERROR "kinfuse run did not write ${f}")
  endif()
endforeach()
file(STRINGS ${WORK}/walk.csv rec_lines)
file(STRINGS ${WORK}/est/walk_estimates.csv est_lines)
list(LENGTH rec_lines n_rec)
list(LENGTH est_lines n_est)
if(NOT n_rec EQUAL n_est)
  message(FATAL_ERROR "estimates have ${n_est} lines, the recording ${n_rec}")
endif()
