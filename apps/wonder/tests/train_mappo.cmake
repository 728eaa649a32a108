# cli/train_mappo: `wonder train-mappo` at a tiny size (2 updates of 2 rollout episodes, 3 UAVs,
# 5 m service cells, 2 PPO epochs): the model file loads as the `mappo` method and runs an
# episode, the curve has a header and one row per update, the same seed gives the same files
# byte for byte with other --jobs, and a run stopped after 1 update and continued to 2 gives
# the same files too.
# Usage: cmake -DWONDER=<wonder binary> -DOUT=<directory> -P train_mappo.cmake
set(common --train-scenes 2 --cell 5 --uavs 3 --warmup 5 --steps 10 --episodes 2 --epochs 2
  --seed 4 -q)
file(REMOVE_RECURSE "${OUT}")
function(train dir updates jobs)
  execute_process(COMMAND "${WONDER}" train-mappo ${common} --updates ${updates} --jobs ${jobs}
    --out "${OUT}/${dir}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "train-mappo --updates ${updates} into ${dir} failed (${rc}):\n${out}${err}")
  endif()
  message(STATUS "${out}")
endfunction()
train(a 2 1)
train(b 2 2)
train(c 1 1)
train(c 2 1)
file(STRINGS "${OUT}/a/mappo-curve.csv" rows)
list(LENGTH rows n)
list(GET rows 0 header)
if(NOT n EQUAL 3 OR NOT header MATCHES "^update,episodes,decisions,mean_return,final_J")
  message(FATAL_ERROR "mappo-curve.csv has ${n} lines (need a header and 2 rows):\n${rows}")
endif()
foreach(f mappo.wnn mappo-curve.csv)
  file(SHA256 "${OUT}/a/${f}" a)
  foreach(dir b c)
    file(SHA256 "${OUT}/${dir}/${f}" other)
    if(NOT a STREQUAL other)
      message(FATAL_ERROR "${dir}/${f} differs from a/${f} (same seed)")
    endif()
  endforeach()
endforeach()
# --models: an empty folder, so the shipped WONDER files (trained with 2 m cells) do not warn.
file(MAKE_DIRECTORY "${OUT}/no-models")
execute_process(COMMAND "${WONDER}" run --method mappo --mappo-model "${OUT}/a/mappo.wnn"
  --models "${OUT}/no-models"
  --cell 5 --uavs 3 --warmup 5 --steps 10 --no-png -q --out "${OUT}/run"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR err MATCHES "warning")
  message(FATAL_ERROR "wonder run --method mappo failed (${rc}):\n${out}${err}")
endif()
message(STATUS "train-mappo: same seed, same files (--jobs 1 and 2, resumed); mappo runs")
