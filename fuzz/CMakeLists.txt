# libFuzzer targets, one per parser. Built by scripts/sanitize.sh with clang and
# -fsanitize=fuzzer-no-link,address,undefined on the whole tree; each target links libFuzzer's
# main (-fsanitize=fuzzer). A finding is anything but a parsed value or the parser's own
# documented error: another exception, a crash, undefined behaviour, a leak, a timeout.
foreach(parser pcd ply scenario_yaml planner_config vehicle_yaml trajectory_json)
  add_executable(fuzz_${parser} ${parser}_fuzz.cpp)
  target_include_directories(fuzz_${parser} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${parser} PRIVATE ${NEEDLE_WARNINGS})
  target_link_libraries(fuzz_${parser} PRIVATE needle_cli)
  target_link_options(fuzz_${parser} PRIVATE -fsanitize=fuzzer)
endforeach()
