# Runs `scalestudy simulate` as a user would and checks its files and its errors.
file(REMOVE_RECURSE "${OUT_DIR}")
file(MAKE_DIRECTORY "${OUT_DIR}")

execute_process(
  COMMAND "${SCALESTUDY}" simulate --users 1 --alphas 0.5 --iterations 2 --samples 20
          --validation 3 --feedback scale,soft_choice --algorithm information,random --threads 2
          --quiet --out "${OUT_DIR}/sim.json"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "simulate failed (${rc}): ${err}")
endif()
if(NOT EXISTS "${OUT_DIR}/sim.json" OR NOT EXISTS "${OUT_DIR}/sim.csv")
  message(FATAL_ERROR "simulate did not write sim.json and sim.csv")
endif()
file(READ "${OUT_DIR}/sim.json" json)
string(JSON n_results LENGTH "${json}" results)
if(NOT n_results EQUAL 4)
  message(FATAL_ERROR "expected 4 (feedback, algorithm) results, got ${n_results}")
endif()
string(JSON n_iterations LENGTH "${json}" results 0 iterations)
if(NOT n_iterations EQUAL 3)
  message(FATAL_ERROR "expected k = 0..2, got ${n_iterations} entries")
endif()
string(JSON k GET "${json}" results 0 iterations 2 k)
string(JSON alignment_mean GET "${json}" results 0 iterations 2 alignment mean)
string(JSON ll_std GET "${json}" results 0 iterations 2 log_likelihood std)
string(JSON wall GET "${json}" run wall_time_seconds)
string(JSON sigma GET "${json}" config sigma)
if(NOT k EQUAL 2)
  message(FATAL_ERROR "bad k: ${k}")
endif()
file(STRINGS "${OUT_DIR}/sim.csv" csv_lines)
list(LENGTH csv_lines n_lines)
if(NOT n_lines EQUAL 13)  # header + 4 conditions x 3 iterations
  message(FATAL_ERROR "expected 13 CSV lines, got ${n_lines}")
endif()

# Bad input: a clear message and a non-zero exit.
foreach(bad "--feedback;likert" "--algorithm;entropy" "--alphas;0.5,x" "--features;/nonexistent.csv" "--epsilon;0.3")
  execute_process(COMMAND "${SCALESTUDY}" simulate ${bad} --users 1 --iterations 1 --quiet
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc EQUAL 0)
    message(FATAL_ERROR "simulate ${bad} should fail")
  endif()
  if(NOT err MATCHES "scalestudy simulate: ")
    message(FATAL_ERROR "simulate ${bad}: no clear message: ${err}")
  endif()
endforeach()
