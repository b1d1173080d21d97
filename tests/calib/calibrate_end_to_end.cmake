# `kinfuse simulate` (nominal description, 10 deg mounting and 3 cm lever-arm errors), then
# `kinfuse calibrate` writes CAL.yaml, which `kinfuse run --description` accepts; a topology whose
# IMU sources the recording lacks fails with exit code 1, names the source and writes nothing.
file(REMOVE_RECURSE ${WORK})
function(run_cmd expect_rc)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}${err}")
  set(last_out "${out}${err}" PARENT_SCOPE)
  if(NOT rc EQUAL ${expect_rc})
    message(FATAL_ERROR "exit code ${rc}, expected ${expect_rc}: ${ARGN}")
  endif()
endfunction()
run_cmd(0 ${KINFUSE} simulate --minutes 0.75 --seed 2 --mount-error-deg 10 --lever-arm-error-cm 3
        --trial walk --quiet --out ${WORK})
file(READ ${WORK}/walk_description.yaml desc)
if(NOT desc MATCHES "q_si: \\[1.000000, 0.000000, 0.000000, 0.000000\\]")
  message(FATAL_ERROR "the default description does not hold the nominal (identity) q_si")
endif()
run_cmd(0 ${KINFUSE} calibrate --config ${SOURCE}/configs/lower_body_7.yaml
        --recording ${WORK}/walk.csv --out ${WORK}/cal/walk_cal.yaml)
file(READ ${WORK}/cal/walk_cal.yaml cal)
foreach(s r_foot r_shank r_thigh hat l_thigh l_shank l_foot)
  if(NOT cal MATCHES "#   ${s} heading: estimated")
    message(FATAL_ERROR "CAL.yaml does not report the heading of ${s} as estimated")
  endif()
endforeach()
run_cmd(0 ${KINFUSE} run --config ${SOURCE}/configs/lower_body_7.yaml --recording ${WORK}/walk.csv
        --description ${WORK}/cal/walk_cal.yaml --out ${WORK}/est/walk --quiet)
if(NOT EXISTS ${WORK}/est/walk_estimates.csv)
  message(FATAL_ERROR "kinfuse run with the calibration wrote no estimates")
endif()
# Wrong topology: the recording has no IMU source `imu`.
run_cmd(1 ${KINFUSE} calibrate --config ${SOURCE}/configs/single_segment.yaml
        --recording ${WORK}/walk.csv --out ${WORK}/cal/wrong.yaml)
if(EXISTS ${WORK}/cal/wrong.yaml)
  message(FATAL_ERROR "a failed calibration left a file")
endif()
if(NOT last_out MATCHES "error")
  message(FATAL_ERROR "no error message for the wrong topology")
endif()
# Standing only: nothing but inclinations can be estimated (written, refusals named).
run_cmd(0 ${KINFUSE} simulate --minutes 0.3 --seed 2 --set still_s=30 --trial stand --quiet
        --out ${WORK})
run_cmd(0 ${KINFUSE} calibrate --config ${SOURCE}/configs/lower_body_7.yaml
        --recording ${WORK}/stand.csv --out ${WORK}/cal/stand.yaml)
if(NOT last_out MATCHES "r_shank heading refused: (no walking|too short)")
  message(FATAL_ERROR "the standing-only refusals are not named")
endif()
# A negative window for the hips' heading transfer is a usage error naming the option (exit 2),
# nothing written.
run_cmd(2 ${KINFUSE} calibrate --config ${SOURCE}/configs/lower_body_7.yaml
        --recording ${WORK}/walk.csv --out ${WORK}/cal/neg.yaml --hip-heading-window-s -1)
if(EXISTS ${WORK}/cal/neg.yaml OR NOT last_out MATCHES "--hip-heading-window-s must be >= 0")
  message(FATAL_ERROR "a negative --hip-heading-window-s was not refused by name")
endif()
# --lever-arms: an unknown place is a usage error naming the option; effective is accepted.
run_cmd(2 ${KINFUSE} calibrate --config ${SOURCE}/configs/lower_body_7.yaml
        --recording ${WORK}/walk.csv --out ${WORK}/cal/bad_place.yaml --lever-arms anatomical)
if(EXISTS ${WORK}/cal/bad_place.yaml OR NOT last_out MATCHES "--lever-arms must be geometric or")
  message(FATAL_ERROR "an unknown --lever-arms was not refused by name")
endif()
run_cmd(0 ${KINFUSE} calibrate --config ${SOURCE}/configs/lower_body_7.yaml
        --recording ${WORK}/walk.csv --out ${WORK}/cal/effective.yaml --lever-arms effective
        --quiet)
