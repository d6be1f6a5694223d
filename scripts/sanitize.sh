#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer build (clang) into ./build-asan (set
# SANITIZE_BUILD_DIR to change): the fast unit-test executables, run under the sanitizers,
# then the fuzz targets (fuzz/), each for FUZZ_SECONDS (default 20) on a copy of its corpus.
# Left out as too slow under the sanitizers (10-60 s each there; all run in the Release
# suite): the flight, explore, viz (browser), planner (office), refine and cli executables,
# and the tests excluded below (offices, whole forests, exhaustive searches).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${SANITIZE_BUILD_DIR:-build-asan}
fuzz_seconds=${FUZZ_SECONDS:-20}
jobs=$(nproc)

sanitizers="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
# Coverage for libFuzzer on everything the fuzz targets reach; harmless for the tests.
flags="-O1 -g1 ${sanitizers} -fsanitize=fuzzer-no-link"
CC=clang CXX=clang++ cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_C_FLAGS_SANITIZE="$flags" -DCMAKE_CXX_FLAGS_SANITIZE="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS_SANITIZE="${sanitizers}" \
  -DNEEDLE_BUILD_TESTS=ON -DNEEDLE_BUILD_BENCH=OFF -DNEEDLE_BUILD_FUZZ=ON >/dev/null

unit_tests=(core map scenario io collision corridor search control verify sim guide)
declare -A excluded=(
  [scenario]="Generators.Office*:Generators.RoutesExistForTheVehicleCentre:Generators.SameSeed*:Generators.DifferentSeeds*"
  [corridor]="BuildCorridor.PosSeedPointsWithClearanceHaveBodyRoom:BuildCorridor.Office*:BuildCorridor.WindowAndForestScenarios:BuildCorridor.RandomMapsGiveSafeOverlappingCorridors"
  [search]="SearchBaseA.TimeBoundExpandsFewerNodesAndStaysBelowTheCost"
  [guide]="CountForcedJumps.*"
)
fuzz_targets=(pcd ply scenario_yaml planner_config vehicle_yaml trajectory_json)
targets=()
for t in "${unit_tests[@]}"; do targets+=("${t}_tests"); done
for f in "${fuzz_targets[@]}"; do targets+=("fuzz_${f}"); done
cmake --build "$build_dir" -j "$jobs" --target "${targets[@]}"

# A finding stops the run: any sanitizer report is an error, leaks included.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
echo "== unit tests under ASan + UBSan"
for t in "${unit_tests[@]}"; do printf '%s %s\n' "$t" "-${excluded[$t]:-}"; done |
  xargs -P "$jobs" -L 1 bash -c '
    if ! "$0/tests/$1/$1_tests" --gtest_brief=1 --gtest_filter="$2" >"$0/$1_asan.log" 2>&1; then
      cat "$0/$1_asan.log"; echo "FAILED under the sanitizers: $1_tests"; exit 255
    fi
    tail -n 1 "$0/$1_asan.log" | sed "s/^/$1_tests: /"' "$build_dir"

echo "== fuzzing, ${fuzz_seconds} s per parser"
for f in "${fuzz_targets[@]}"; do
  work="$build_dir/fuzz_corpus/$f"
  rm -rf "$work" && mkdir -p "$work"
  # New inputs go to the scratch copy; the committed corpus stays as it is.
  "$build_dir/fuzz/fuzz_$f" -max_total_time="$fuzz_seconds" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
    -print_final_stats=1 -artifact_prefix="$build_dir/fuzz_$f-" "$work" "fuzz/corpus/$f" \
    >"$build_dir/fuzz_$f.log" 2>&1 || { tail -n 60 "$build_dir/fuzz_$f.log"; echo "FUZZ FINDING: $f"; exit 1; }
  echo "fuzz_$f: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$build_dir/fuzz_$f.log" | grep -o '[0-9]*$') inputs, no finding"
done
