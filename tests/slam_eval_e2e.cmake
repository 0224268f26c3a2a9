# Runs kestrel-slam-eval on an excerpt of the Intel log: it must print one JSON object with the
# documented fields, score relations written here, count a malformed line, write its poses and map,
# and exit 2 on a bad flag and 1 on a missing log.
# cmake -DEVAL=<kestrel-slam-eval> -DSOURCE=<source dir> -DWORK=<dir> -P slam_eval_e2e.cmake
# The excerpt is cut here from ../shared (never copied into the repository): the first 10 FLASER
# lines of intel.gfs.log, each with the ODOM line before it and the ODOM and NEFF lines after it.
set(shared_log ${SOURCE}/../shared/data/laser/intel.gfs.log)
if(NOT EXISTS ${shared_log})
  message(FATAL_ERROR "the Intel log is not at ${shared_log}")
endif()
file(STRINGS ${shared_log} lines)
list(LENGTH lines line_count)
string(CONCAT excerpt "# Excerpt of ../shared/data/laser/intel.gfs.log (Radish, Intel Research Lab; "
       "corrected by GMapping):\n# its first 10 FLASER lines, each with the ODOM before and the "
       "ODOM and NEFF after.\n")
set(scans 0)
math(EXPR last "${line_count} - 1")
foreach(i RANGE 1 ${last})
  if(scans EQUAL 10)
    break()
  endif()
  list(GET lines ${i} line)
  if(line MATCHES "^FLASER ")
    math(EXPR from "${i} - 1")
    math(EXPR to "${i} + 2")
    foreach(j RANGE ${from} ${to})
      list(GET lines ${j} piece)
      string(APPEND excerpt "${piece}\n")
    endforeach()
    math(EXPR scans "${scans} + 1")
  endif()
endforeach()
set(log ${WORK}/intel_excerpt.log)
file(WRITE ${log} "${excerpt}")
# Three relations: two between scans of the excerpt (32.9068 s, 35.1051 s, 36.46 s), one without a
# scan within 0.1 s (40.0 s), and one malformed line.
file(WRITE ${WORK}/excerpt.relations
     "32.9068 35.1051 0 0 0 0 0 -0.58\n35.1051 36.46 0 0 0 0 0 -0.5\n36.46 40.0 0 0 0 0 0 0\nbad line\n")
file(READ ${log} text)
file(WRITE ${WORK}/excerpt_broken.log "${text}FLASER 180 1.0 2.0\n")
execute_process(COMMAND ${EVAL} ${WORK}/excerpt_broken.log --relations ${WORK}/excerpt.relations
                        --particles 5 --seed 2 --poses-out ${WORK}/excerpt_poses.txt
                        --map-out ${WORK}/excerpt_map.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE json ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "kestrel-slam-eval exited with ${rc}: ${err}")
endif()
foreach(field scans relations_used relations_skipped trans_mean_m trans_std_m rot_mean_deg rot_std_deg
        trans2_mean_m2 rot2_mean_deg2 wall_s ms_per_scan particles proposal seed log_problems
        mean_effective_sample_size scans_degraded scans_lost)
  string(JSON value ERROR_VARIABLE e GET "${json}" ${field})
  if(e)
    message(FATAL_ERROR "the JSON lacks ${field}: ${e}\n${json}")
  endif()
endforeach()
foreach(check "scans;10" "log_problems;1" "relation_problems;1" "relations_used;2" "relations_skipped;1"
        "particles;5" "seed;2")
  list(GET check 0 field)
  list(GET check 1 expected)
  string(JSON value GET "${json}" ${field})
  if(NOT value EQUAL expected)
    message(FATAL_ERROR "${field} is ${value}, expected ${expected}\n${json}")
  endif()
endforeach()
if(NOT err MATCHES "excerpt_broken.log:43: FLASER with 180 beams needs 191 fields")
  message(FATAL_ERROR "the malformed line is not reported with its number: ${err}")
endif()
file(STRINGS ${WORK}/excerpt_poses.txt poses)
list(LENGTH poses n)
if(NOT n EQUAL 10 OR NOT poses MATCHES "^32.906800 ")
  message(FATAL_ERROR "expected 10 poses from t = 32.9068, got ${n}: ${poses}")
endif()
file(SIZE ${WORK}/excerpt_map.png map_size)
if(map_size LESS 100)
  message(FATAL_ERROR "the map is ${map_size} bytes")
endif()
# Without --relations the metric is null.
execute_process(COMMAND ${EVAL} ${log} --particles 2 RESULT_VARIABLE rc OUTPUT_VARIABLE json)
string(JSON type TYPE "${json}" trans_mean_m)
if(NOT rc EQUAL 0 OR NOT type STREQUAL "NULL")
  message(FATAL_ERROR "without relations: exit ${rc}, trans_mean_m is ${type}")
endif()
execute_process(COMMAND ${EVAL} ${log} --particles x RESULT_VARIABLE rc ERROR_QUIET)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "a bad number should exit 2, got ${rc}")
endif()
execute_process(COMMAND ${EVAL} ${log} --no-such-flag RESULT_VARIABLE rc ERROR_QUIET)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "an unknown flag should exit 2, got ${rc}")
endif()
execute_process(COMMAND ${EVAL} ${WORK}/no_such.log RESULT_VARIABLE rc ERROR_QUIET)
if(NOT rc EQUAL 1)
  message(FATAL_ERROR "a missing log should exit 1, got ${rc}")
endif()
