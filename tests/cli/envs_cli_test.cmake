# `scalestudy envs generate` and `scalestudy render` as a user runs them.
file(REMOVE_RECURSE "${OUT_DIR}")
execute_process(COMMAND "${SCALESTUDY}" envs generate fetch --n 12 --out "${OUT_DIR}/fetch"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "envs generate fetch failed: ${err}")
endif()
foreach(f features.csv factors.csv environment.txt)
  if(NOT EXISTS "${OUT_DIR}/fetch/${f}")
    message(FATAL_ERROR "envs generate fetch did not write ${f}")
  endif()
endforeach()
execute_process(COMMAND "${SCALESTUDY}" envs generate driver --n 3 --variant original --out "${OUT_DIR}/driver"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "envs generate driver failed: ${err}")
endif()
file(STRINGS "${OUT_DIR}/driver/features.csv" lines)
list(GET lines 0 header)
if(NOT header STREQUAL "id,lane_keeping,speed_deviation,heading,proximity_mean")
  message(FATAL_ERROR "unexpected header: ${header}")
endif()
foreach(f controls.csv weights.csv states.csv)
  if(NOT EXISTS "${OUT_DIR}/driver/${f}")
    message(FATAL_ERROR "envs generate driver did not write ${f}")
  endif()
endforeach()

# Render twice: the second run skips what is up to date.
execute_process(COMMAND "${SCALESTUDY}" render --set "${OUT_DIR}/driver" --threads 2
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "rendered 3 videos, 0 up to date")
  message(FATAL_ERROR "render failed: ${err}")
endif()
execute_process(COMMAND "${SCALESTUDY}" render --set "${OUT_DIR}/driver"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "rendered 0 videos, 3 up to date")
  message(FATAL_ERROR "second render did not skip: ${err}")
endif()
foreach(id d000 d001 d002)
  if(NOT EXISTS "${OUT_DIR}/driver/videos/${id}.mp4" OR NOT EXISTS "${OUT_DIR}/driver/videos/${id}.jpg")
    message(FATAL_ERROR "missing video or poster for ${id}")
  endif()
endforeach()

# Bad input: clear messages, non-zero exits.
foreach(bad "envs;generate;boat;--out;${OUT_DIR}/x" "envs;generate;driver" "envs;generate;fetch;--n;100;--out;${OUT_DIR}/y"
            "render;--set;${OUT_DIR}/nothing" "envs;generate;driver;--variant;huge;--out;${OUT_DIR}/z")
  execute_process(COMMAND "${SCALESTUDY}" ${bad} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc EQUAL 0 OR NOT err MATCHES "scalestudy")
    message(FATAL_ERROR "'${bad}' should fail with a message, got ${rc}: ${err}")
  endif()
endforeach()
