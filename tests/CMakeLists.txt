# The tests, by ctest label (README, "Tests"):
#   unit    the unit tests (tests/test_*.c; each a list of named cases, tests/check.h), the
#           case runner itself (check_self), the layer check (check_layers.sh) and the
#           engine-only program (engine_only.c)
#   stress  test_stress, the numerical stress suite (also unit)
#   cli     the command-line tool end to end (test_cli.sh, test_sweep.sh, readme_schema)
#   san     every test again under ASan+UBSan (KC_SANITIZE_TESTS; the _san names)
#   fuzz    the fuzzers over their corpora (KC_FUZZ; tests/fuzz)
# e.g. ctest --test-dir build -L unit, or -LE san for the plain half. Every test runs from
# any working directory: the C tests find their data through KC_SOURCE_DIR (compiled in,
# tests/check.h KC_SRC), the scripts cd to the source root themselves. A unit test binary
# takes case filters: build/tests/test_chain --list, build/tests/test_chain jumps.
# The sanitized tests read the LeakSanitizer suppressions of tests/lsan.supp (a libconfig
# defect, explained there).
set(KC_LSAN_ENV LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp)
set(KC_TESTS test_kresling test_chain test_coupled test_cycle test_scene test_world test_anchor test_elastic test_elastic_table test_run test_engine test_study
             test_stress test_snap test_provenance test_replay)

# kc_add_test(NAME SOURCE LIBRARY LABELS): the test executable NAME from SOURCE linked with
# LIBRARY, and its ctest NAME, plain and (KC_SANITIZE_TESTS) as NAME_san against LIBRARY_san
# with the label san added.
function(kc_add_test name source lib labels)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${KC_WARNINGS})
  target_compile_definitions(${name} PRIVATE KC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE ${lib})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${labels}")
  if(KC_SANITIZE_TESTS)
    add_executable(${name}_san ${source})
    target_compile_options(${name}_san PRIVATE ${KC_WARNINGS} ${KC_SAN_FLAGS})
    target_compile_definitions(${name}_san PRIVATE KC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    target_link_libraries(${name}_san PRIVATE ${lib}_san)
    add_test(NAME ${name}_san COMMAND ${name}_san)
    set_tests_properties(${name}_san PROPERTIES ENVIRONMENT "${KC_LSAN_ENV}" LABELS "${labels};san")
  endif()
endfunction()

# test_plot: the plots, from kc_plot (the static library of the plot module's sources)
kc_add_test(test_plot test_plot.c kc_plot unit)
foreach(t ${KC_TESTS})
  if(t STREQUAL "test_stress")
    kc_add_test(${t} ${t}.c kc_sim "unit;stress")
  else()
    kc_add_test(${t} ${t}.c kc_sim unit)
  endif()
endforeach()

# The case runner itself (tests/check.h): filters, --list, exit statuses, set-up, tear-down.
add_executable(check_self check_self.c)
target_compile_options(check_self PRIVATE ${KC_WARNINGS})
target_include_directories(check_self PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(check_self PRIVATE m)
add_test(NAME check_self COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_self.sh $<TARGET_FILE:check_self>)
set_tests_properties(check_self PROPERTIES LABELS unit)

# The layers (CMakeLists.txt): no file of a layer includes a header of a layer above it or
# of a library linked only above it; the checker itself against planted offences.
add_test(NAME layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.sh ${CMAKE_SOURCE_DIR})
add_test(NAME layers_self_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.sh --self-test)
set_tests_properties(layers layers_self_test PROPERTIES LABELS unit)

# kc_link_closure(TARGET VAR): every library TARGET links, directly or through the link
# interfaces of the libraries it links (read at configure time: any generator, and not
# hidden by the linker's --as-needed as ldd's view is).
function(kc_link_closure target var)
  get_target_property(todo ${target} LINK_LIBRARIES)
  set(seen "")
  while(todo)
    list(POP_FRONT todo lib)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" lib "${lib}")
    if(lib IN_LIST seen)
      continue()
    endif()
    list(APPEND seen "${lib}")
    if(TARGET ${lib})
      get_target_property(deps ${lib} INTERFACE_LINK_LIBRARIES)
      if(deps)
        list(APPEND todo ${deps})
      endif()
    endif()
  endwhile()
  set(${var} "${seen}" PARENT_SCOPE)
endfunction()

# A program that only wants the engine links kc_engine (GSL and ODE) and nothing above it:
# it runs the prototype; neither its CMake link closure (build/tests/engine_only.links) nor
# ldd shows libconfig, jansson, PLplot, libcsv, OpenMP, MPI or a layer above the engine.
kc_add_test(engine_only engine_only.c kc_engine unit)
kc_link_closure(engine_only KC_ENGINE_ONLY_LINKS)
string(REPLACE ";" "\n" KC_ENGINE_ONLY_LINKS "${KC_ENGINE_ONLY_LINKS}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/engine_only.links "${KC_ENGINE_ONLY_LINKS}\n")
add_test(NAME engine_only_links
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.sh --links $<TARGET_FILE:engine_only>
                 ${CMAKE_CURRENT_BINARY_DIR}/engine_only.links)
set_tests_properties(engine_only_links PROPERTIES LABELS unit)

# kc_add_cli_test(NAME SCRIPT): the shell test SCRIPT (tests/cli_common.sh) against crawl, and
# (KC_SANITIZE_TESTS) as NAME_san against crawl_san.
function(kc_add_cli_test name script)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -E env CRAWL=$<TARGET_FILE:crawl>
           bash ${CMAKE_CURRENT_SOURCE_DIR}/${script})
  set_tests_properties(${name} PROPERTIES LABELS cli)
  if(KC_SANITIZE_TESTS)
    add_test(NAME ${name}_san COMMAND ${CMAKE_COMMAND} -E env CRAWL=$<TARGET_FILE:crawl_san>
             bash ${CMAKE_CURRENT_SOURCE_DIR}/${script})
    set_tests_properties(${name}_san PROPERTIES ENVIRONMENT "${KC_LSAN_ENV}" LABELS "cli;san")
  endif()
endfunction()

# The command-line tool, end to end: exit codes, error texts, JSON schema, atomic outputs.
kc_add_cli_test(cli test_cli.sh)

# crawl sweep serially, with 2 OpenMP threads and under mpirun: byte-identical CSV files
# (exit 77, shown as skipped, only when mpirun cannot start 2 processes on this machine).
add_test(NAME sweep COMMAND ${CMAKE_COMMAND} -E env CRAWL=$<TARGET_FILE:crawl>
         bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep.sh)
set_tests_properties(sweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS cli)
if(KC_SANITIZE_TESTS)
  add_test(NAME sweep_san COMMAND ${CMAKE_COMMAND} -E env CRAWL=$<TARGET_FILE:crawl_san>
           bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep.sh)
  set_tests_properties(sweep_san PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                       ENVIRONMENT "${KC_LSAN_ENV}" LABELS "cli;san")
endif()

# crawl starts near the floor (README "Start-up time"): GSL, ODE, libconfig, jansson, libcsv
# and nettle linked statically, MPI and PLplot not linked (crawl-mpi, the plot module); the
# plot module needs PLplot and none of the layers' libraries (it uses the executable's).
# With GCC also no libgomp and no libgcc_s (linked statically) and no PIE (an ELF of type
# EXEC: no relative relocations at start-up).
set(KC_NOT_LINKED gsl|gslcblas|ode|config|jansson|csv|nettle|mpi|plplot|cairo)
set(KC_EXEC_TYPE "")
if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
  string(APPEND KC_NOT_LINKED "|gomp|gcc_s")
  set(KC_EXEC_TYPE "readelf -h \"$1\" | grep -q 'Type: *EXEC';")
endif()
add_test(NAME crawl_links
         COMMAND bash -c "set -e; l=$(ldd \"$1\"); echo \"$l\"; ! grep -E 'lib(${KC_NOT_LINKED})[.]' <<<\"$l\"; ${KC_EXEC_TYPE} grep -q libplplot <(ldd \"$2\"); ! grep -E 'lib(gsl|ode|config|jansson)[.]' <(ldd \"$2\"); grep -q libmpi <(ldd \"$3\")"
                 _ $<TARGET_FILE:crawl> $<TARGET_FILE:kcrawl_plot> $<TARGET_FILE:crawl-mpi>)
set_tests_properties(crawl_links PROPERTIES LABELS cli)

# The README's scene-key table is generated from the schema: it must be current.
add_test(NAME readme_schema
         COMMAND bash -c "diff <(\"$1\" schema --markdown) <(sed -n '/<!-- schema:begin -->/,/<!-- schema:end -->/p' \"$2\" | sed '1d;$d')"
                 _ $<TARGET_FILE:crawl> ${CMAKE_SOURCE_DIR}/README.md)
set_tests_properties(readme_schema PROPERTIES LABELS cli)

# The 3D replay (crawl run --animate, sim/io/replay.h): the page in headless Chromium (Debian's
# chromium, WebGL on SwiftShader; puppeteer-core from the build's npm tree, build/viewer),
# networking off: no console errors, two pictures around the first stretch jump, not blank,
# differing where the robot moved. The glTF file through the Khronos validator (gltf-validator
# from the same npm tree): no errors.
add_test(NAME replay_page
         COMMAND bash -c "set -e; d=$(mktemp -d); trap 'rm -rf \"$d\"' EXIT; \"$1\" run \"$2\" --cycles 2 --animate \"$d/replay.html\" >/dev/null; node \"$3\" \"$d/replay.html\" \"$4\""
                 _ $<TARGET_FILE:crawl> ${CMAKE_SOURCE_DIR}/scenes/prototype.cfg
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_replay_page.mjs ${CMAKE_BINARY_DIR}/viewer)
set_tests_properties(replay_page PROPERTIES LABELS cli TIMEOUT 240)
add_test(NAME replay_gltf
         COMMAND bash -c "set -e; d=$(mktemp -d); trap 'rm -rf \"$d\"' EXIT; \"$1\" run \"$2\" --cycles 2 --animate \"$d/replay.glb\" >/dev/null; \"$1\" run \"$2\" --cycles 2 --animate \"$d/replay.html\" >/dev/null; \"$1\" run \"$2\" --cycles 1 --set engine='\"analytic\"' --animate \"$d/replay.gltf\" >/dev/null; node \"$3\" \"$4\" \"$d/replay.html\" \"$d/replay.glb\" \"$d/replay.gltf\""
                 _ $<TARGET_FILE:crawl> ${CMAKE_SOURCE_DIR}/scenes/prototype.cfg
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_replay_gltf.mjs ${CMAKE_BINARY_DIR}/viewer)
set_tests_properties(replay_gltf PROPERTIES LABELS cli TIMEOUT 120)
# crawl run --animate / --frame end to end: errors, formats, the still (tests/test_replay_cli.sh)
kc_add_cli_test(replay_cli test_replay_cli.sh)
# Without npm the configuration stops, saying why and what to install.
add_test(NAME replay_no_npm
         COMMAND bash -c "d=$(mktemp -d); trap 'rm -rf \"$d\"' EXIT; ! cmake -S \"$1\" -B \"$d\" -DKC_NPM=KC_NPM-NOTFOUND >\"$d.log\" 2>&1 && grep -q 'npm or node not found: the 3D replay' \"$d.log\"; rc=$?; rm -f \"$d.log\"; exit $rc"
                 _ ${CMAKE_SOURCE_DIR})
set_tests_properties(replay_no_npm PROPERTIES LABELS unit)
# The library for other programs (README "Use from other programs"):
#   unit     its C API (test_kcrawl: kcrawl.c on the layers, also under ASan+UBSan)
#   python   the Python module kcrawl against crawl --json, --trace and --csv, errors, 1 000
#            calls without growth, 2 threads (tests/python/test_kcrawl.py); the lambda map
#            example on a coarse grid (scenes/examples/lambda_map.py)
#   install  cmake --install into a temporary prefix, consumers through pkg-config and CMake
#            (tests/install/test_install.sh)
kc_add_test(test_kcrawl "test_kcrawl.c;${CMAKE_SOURCE_DIR}/sim/kcrawl/kcrawl.c" kc_sim unit)
set(KC_PYTHON /usr/bin/python3) # Debian's, with python3-cffi and python3-numpy
add_test(NAME python COMMAND ${CMAKE_COMMAND} -E env CRAWL=$<TARGET_FILE:crawl>
         PYTHONPATH=${CMAKE_BINARY_DIR}/python ${KC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_kcrawl.py)
add_test(NAME python_example COMMAND ${CMAKE_COMMAND} -E env CRAWL=$<TARGET_FILE:crawl>
         PYTHONPATH=${CMAKE_BINARY_DIR}/python ${KC_PYTHON}
         ${CMAKE_SOURCE_DIR}/scenes/examples/lambda_map.py --coarse --check)
set_tests_properties(python python_example PROPERTIES LABELS python TIMEOUT 300)
add_test(NAME install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install PROPERTIES LABELS install TIMEOUT 300)
