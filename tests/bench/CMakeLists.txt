# The benchmarks (not part of the test run; README, "Performance"): each one executable,
# built with the project, run by hand from the source root, e.g. build/bench_path. Their
# binaries stay at the top of the build directory (build/bench_*), where the README and
# bench_callgrind.sh look for them.
foreach(b bench_path bench_run bench_sweep bench_table)
  add_executable(${b} ${b}.c)
  target_compile_options(${b} PRIVATE ${KC_WARNINGS})
  target_link_libraries(${b} PRIVATE kc_sim)
  set_target_properties(${b} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()

# bench_startup: whole `crawl` processes against a bare C program (bench_bare), paired
# (README "Start-up time"); it runs the crawl built beside it.
add_executable(bench_bare bare.c)
add_executable(bench_startup bench_startup.c)
target_compile_options(bench_startup PRIVATE ${KC_WARNINGS})
set_target_properties(bench_bare bench_startup PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
add_dependencies(bench_startup bench_bare crawl)
