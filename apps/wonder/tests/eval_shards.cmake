# cli/eval_shards: a small `wonder eval` sweep run whole, as 2 and as 3 shards merged with
# `wonder merge`, and interrupted then resumed (`--resume`), writes the same bytes every time;
# merge refuses an incomplete set of shards and --resume a folder of another sweep.
# Usage: cmake -DWONDER=<wonder binary> -DOUT=<directory> -P eval_shards.cmake
set(base eval --methods flocking,parallel-exhausted --scenes 3 --size 200 --cell 5 --uavs 4
  --warmup 3 --steps 4 --models /nonexistent -q)
set(sweep ${base} --seeds 0-1)
set(files table.json table.md table.csv episodes.csv episodes.jsonl)
file(REMOVE_RECURSE "${OUT}")

function(run_ok)
  execute_process(COMMAND "${WONDER}" ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out
    ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "wonder ${ARGN} failed (${rc}):\n${out}\n${err}")
  endif()
endfunction()

function(same_files a b)
  foreach(f IN LISTS files)
    file(SHA256 "${a}/${f}" ha)
    file(SHA256 "${b}/${f}" hb)
    if(NOT ha STREQUAL hb)
      message(FATAL_ERROR "${b}/${f} differs from ${a}/${f}")
    endif()
  endforeach()
endfunction()

run_ok(${sweep} --out "${OUT}/whole")
file(STRINGS "${OUT}/whole/episodes.jsonl" rows)
list(LENGTH rows n)
if(NOT n EQUAL 12)
  message(FATAL_ERROR "the whole sweep wrote ${n} episodes, not 3 x 2 x 2 = 12")
endif()

foreach(count 2 3)
  set(dirs "")
  math(EXPR last "${count} - 1")
  foreach(i RANGE ${last})
    run_ok(${sweep} --shard ${i}/${count} --out "${OUT}/shard${i}of${count}")
    list(APPEND dirs "${OUT}/shard${i}of${count}")
  endforeach()
  run_ok(merge ${dirs} --out "${OUT}/merged${count}")
  same_files("${OUT}/whole" "${OUT}/merged${count}")
endforeach()

# Shards of a different count overlap: the folder count check must refuse them.
execute_process(COMMAND "${WONDER}" merge "${OUT}/shard0of2" "${OUT}/shard1of3" --out
  "${OUT}/bad" RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "is shard 1 of 3, the others of 2")
  message(FATAL_ERROR "merge of shards of 2 and of 3 did not fail as expected (${rc}): ${err}")
endif()
# One shard of two is not the sweep.
execute_process(COMMAND "${WONDER}" merge "${OUT}/shard0of2" --out "${OUT}/bad"
  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "of the sweep's 12 episodes are there \\(shards not given: 1 of 2\\)")
  message(FATAL_ERROR "merge of one shard of two did not fail as expected (${rc}): ${err}")
endif()

# An interruption: 5 finished episodes and a sixth cut short in the middle of its line.
file(MAKE_DIRECTORY "${OUT}/resumed")
file(COPY_FILE "${OUT}/whole/sweep.json" "${OUT}/resumed/sweep.json")
list(SUBLIST rows 0 5 head)
list(JOIN head "\n" text)
file(WRITE "${OUT}/resumed/episodes.jsonl" "${text}\n{\"scene\":\"city-")
run_ok(${sweep} --resume --out "${OUT}/resumed")
same_files("${OUT}/whole" "${OUT}/resumed")
file(STRINGS "${OUT}/resumed/timings.csv" timed)
list(LENGTH timed t)
if(NOT t EQUAL 8)
  message(FATAL_ERROR "the resumed run timed ${t} lines, not a header and the 7 missing episodes")
endif()

# --resume in the folder of another sweep.
execute_process(COMMAND "${WONDER}" ${base} --seeds 0 --resume --out "${OUT}/whole"
  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "holds another sweep \\(seeds differs\\)")
  message(FATAL_ERROR "--resume of another sweep did not fail as expected (${rc}): ${err}")
endif()
message(STATUS "whole, 2 shards, 3 shards and resumed: the same files")
