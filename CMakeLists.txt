cmake_minimum_required(VERSION 3.16)
project(kresling_crawl VERSION 0.12.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(LIBCONFIG REQUIRED IMPORTED_TARGET libconfig)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot) # --plot (sim/io/plot.c; cairo driver at run time)
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET nettle) # SHA-256 of the scenes (sim/io/provenance.c)
# libcsv (Debian libcsv-dev) reads the measured records (sim/io/measured.c); it has no pkg-config file
find_path(CSV_INCLUDE_DIR csv.h)
find_library(CSV_LIBRARY csv)
if(NOT CSV_INCLUDE_DIR OR NOT CSV_LIBRARY)
  message(FATAL_ERROR "libcsv not found (Debian: apt-get install libcsv-dev)")
endif()
find_package(OpenMP REQUIRED COMPONENTS C)
find_package(Threads REQUIRED) # libgomp.a (below) needs them
find_package(MPI REQUIRED COMPONENTS C) # crawl sweep under mpirun (sim/cli/sweep_mpi.c, crawl-mpi only)

set(KC_WARNINGS -Wall -Wextra -pedantic -Wshadow -Wconversion -Werror=implicit-function-declaration)
set(KC_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
option(KC_SANITIZE_TESTS "Also build and run every test under ASan+UBSan" ON)
# clang's UBSan checks more than gcc's (float-cast-overflow is in clang's "undefined" only):
# with CC=clang the _san flavour also traps float division by zero.
if(CMAKE_C_COMPILER_ID STREQUAL "Clang")
  list(APPEND KC_SAN_FLAGS -fsanitize=float-divide-by-zero)
endif()
# libFuzzer targets (tests/fuzz, run by tests/fuzz/run_fuzzers.sh): clang only.
option(KC_FUZZ "Build the libFuzzer targets in tests/fuzz (needs CMAKE_C_COMPILER=clang)" OFF)
if(KC_FUZZ AND NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "KC_FUZZ needs clang (libFuzzer): configure with -DCMAKE_C_COMPILER=clang-14")
endif()
set(KC_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined,float-divide-by-zero
                  -fno-sanitize-recover=all -fno-omit-frame-pointer -g)

# The version, written here only: <kcrawl/version.h> in the build tree (sim/engine/version.h.in).
configure_file(sim/engine/version.h.in ${CMAKE_BINARY_DIR}/include/kcrawl/version.h @ONLY)
# The git revision of the sources, captured at every build (cmake/git_revision.cmake; the
# provenance of the outputs, sim/io/provenance.h): build/include/kc_git_revision.h.
find_program(KC_GIT git)
add_custom_target(kc_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DGIT=${KC_GIT}
          -DOUT=${CMAKE_BINARY_DIR}/include/kc_git_revision.h -P ${CMAKE_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/include/kc_git_revision.h
  COMMENT "git revision of the sources" VERBATIM)

set(KC_MODEL_SOURCES model/status.c model/gsl_quiet.c model/roots.c model/kresling.c model/chain.c
                      model/descent.c model/tracker.c model/path.c model/cycle.c model/anchor.c
                      model/elastic.c model/gait.c model/snap.c)
# The layers, each one library that links only the layers below it (tests/check_layers.sh):
#   model  (model/)      the mechanics, pure mathematics on GSL
#   engine (sim/engine/) the scene definition and its schema, the drive, the ODE world, runs
#   io     (sim/io/)     scene files (libconfig), reports (jansson), provenance (nettle), records;
#                        plots (PLplot: sim/io/plot.c, in kc_plot and the plot module only)
#   study  (sim/study/)  sweeps, comparisons with measured gaits, fits
#   cli    (sim/cli/)    the `crawl` tool (and crawl-mpi: MPI)
set(KC_ENGINE_SOURCES sim/engine/def.c sim/engine/schema.c sim/engine/limits.c sim/engine/profile.c sim/engine/error.c sim/engine/anchors.c sim/engine/landscape.c sim/engine/paths.c sim/engine/world.c
                      sim/engine/drive.c sim/engine/run.c)
set(KC_IO_SOURCES sim/io/scene.c sim/io/trace.c sim/io/runs.c sim/io/output.c sim/io/report.c sim/io/provenance.c sim/io/measured.c)

# The 3D replay (crawl run --animate, sim/io/replay*.c): its page inlines three.js from the npm
# registry, installed by `npm ci` from the committed sim/viewer/package-lock.json into the
# build tree (build/viewer/node_modules; also the page test's puppeteer-core and the glTF
# validator), and sim/viewer/embed.mjs turns the page, three.js and the viewer script into a C
# source compiled into crawl: the page it writes fetches nothing.
find_program(KC_NPM npm)
find_program(KC_NODE node)
if(NOT KC_NPM OR NOT KC_NODE)
  message(FATAL_ERROR "npm or node not found: the 3D replay (crawl run --animate) inlines three.js, "
                      "which the build installs with npm ci from sim/viewer/package-lock.json "
                      "(Debian: apt-get install npm; README \"Set-up\")")
endif()
set(KC_VIEWER_DIR ${CMAKE_BINARY_DIR}/viewer)
set(KC_VIEWER_SRC ${CMAKE_SOURCE_DIR}/sim/viewer)
file(MAKE_DIRECTORY ${KC_VIEWER_DIR})
add_custom_command(OUTPUT ${KC_VIEWER_DIR}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E copy ${KC_VIEWER_SRC}/package.json ${KC_VIEWER_SRC}/package-lock.json ${KC_VIEWER_DIR}
  COMMAND ${KC_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${KC_VIEWER_DIR}/npm-ci.stamp
  WORKING_DIRECTORY ${KC_VIEWER_DIR}
  DEPENDS ${KC_VIEWER_SRC}/package.json ${KC_VIEWER_SRC}/package-lock.json
  COMMENT "npm ci in ${KC_VIEWER_DIR} (three.js, puppeteer-core, gltf-validator)")
add_custom_command(OUTPUT ${KC_VIEWER_DIR}/viewer_page.c
  COMMAND ${KC_NODE} ${KC_VIEWER_SRC}/embed.mjs ${KC_VIEWER_SRC}/page.html
          ${KC_VIEWER_DIR}/node_modules/three/build/three.module.min.js ${KC_VIEWER_SRC}/viewer.js
          ${KC_VIEWER_DIR}/viewer_page.c
  DEPENDS ${KC_VIEWER_DIR}/npm-ci.stamp ${KC_VIEWER_SRC}/embed.mjs ${KC_VIEWER_SRC}/page.html
          ${KC_VIEWER_SRC}/viewer.js
  COMMENT "Inlining three.js and the replay viewer (sim/viewer/embed.mjs)")
add_custom_target(kc_viewer DEPENDS ${KC_VIEWER_DIR}/viewer_page.c)
list(APPEND KC_IO_SOURCES sim/io/replay.c sim/io/replay_gltf.c ${KC_VIEWER_DIR}/viewer_page.c)
set(KC_STUDY_SOURCES sim/study/sweep.c sim/study/compare.c sim/study/fit.c
                     sim/study/study_report.c)
# The plots (PLplot, cairo) are not in the layer libraries: kc_plot (a static library, for
# the tests) and the module kcrawl_plot.so that `crawl` loads on the first --plot
# (sim/cli/plot_module.h; README "Start-up time").
set(KC_PLOT_SOURCES sim/io/plot.c sim/study/sweep_plot.c sim/io/replay_plot.c)
# crawl: no MPI (under an MPI launcher `crawl sweep` hands over to crawl-mpi, sim/cli/sweep_mpi.h)
set(KC_CLI_SOURCES sim/cli/crawl.c sim/cli/companion.c sim/cli/plot_load.c)

# Static dependencies (README "Start-up time"): a target with the property KC_STATIC_DEPS set
# (the `crawl` tools) links Debian's archives of GSL, ODE, libconfig, jansson, libcsv and nettle;
# every other target (the tests, the sanitized flavour, a shared library) the shared ones.
# kc_dep(VAR SHARED ARCHIVE... [EXTRA libs]): VAR, the link item choosing between the two (the
# shared one when an archive is missing).
function(kc_dep var shared)
  cmake_parse_arguments(D "" "" "ARCHIVES;EXTRA" ${ARGN})
  set(paths "")
  foreach(a ${D_ARCHIVES})
    find_library(KC_ARCHIVE_${a} NAMES lib${a}.a)
    if(NOT KC_ARCHIVE_${a})
      set(${var} ${shared} PARENT_SCOPE)
      return()
    endif()
    list(APPEND paths ${KC_ARCHIVE_${a}})
  endforeach()
  string(MAKE_C_IDENTIFIER "kc_static_${var}" lib)
  add_library(${lib} INTERFACE)
  if(TARGET ${shared})
    target_include_directories(${lib} INTERFACE $<TARGET_PROPERTY:${shared},INTERFACE_INCLUDE_DIRECTORIES>)
    target_compile_options(${lib} INTERFACE $<TARGET_PROPERTY:${shared},INTERFACE_COMPILE_OPTIONS>)
  endif()
  target_link_libraries(${lib} INTERFACE ${paths} ${D_EXTRA})
  set(${var} "$<IF:$<BOOL:$<TARGET_PROPERTY:KC_STATIC_DEPS>>,${lib},${shared}>" PARENT_SCOPE)
endfunction()
kc_dep(KC_GSL PkgConfig::GSL ARCHIVES gsl gslcblas EXTRA m)
# libode.a is C++: libstdc++ linked statically too (its ~1 700 symbol bindings were most of the
# loader's remaining work: README "Start-up time"); it calls libccd, which Debian ships shared
# only (libccd2, a dependency of libode-dev).
find_library(KC_CCD NAMES ccd libccd.so.2)
execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libstdc++.a OUTPUT_VARIABLE KC_STDCXX_A
                OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT IS_ABSOLUTE "${KC_STDCXX_A}" OR NOT EXISTS "${KC_STDCXX_A}")
  set(KC_STDCXX_A stdc++)
endif()
kc_dep(KC_ODE PkgConfig::ODE ARCHIVES ode EXTRA ${KC_CCD} ${KC_STDCXX_A} m)
kc_dep(KC_LIBCONFIG PkgConfig::LIBCONFIG ARCHIVES config)
kc_dep(KC_JANSSON PkgConfig::JANSSON ARCHIVES jansson)
kc_dep(KC_CSV ${CSV_LIBRARY} ARCHIVES csv)
kc_dep(KC_NETTLE PkgConfig::NETTLE ARCHIVES nettle)
# OpenMP (the serial sweep's threads): GCC's libgomp.a (a shared libgomp and the libgcc_s it
# loads were two of the six libraries left at start-up: README "Start-up time").
execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libgomp.a OUTPUT_VARIABLE KC_GOMP_A
                OUTPUT_STRIP_TRAILING_WHITESPACE)
if(CMAKE_C_COMPILER_ID STREQUAL "GNU" AND IS_ABSOLUTE "${KC_GOMP_A}" AND EXISTS "${KC_GOMP_A}")
  add_library(kc_static_openmp INTERFACE)
  target_compile_options(kc_static_openmp INTERFACE $<TARGET_PROPERTY:OpenMP::OpenMP_C,INTERFACE_COMPILE_OPTIONS>)
  target_link_libraries(kc_static_openmp INTERFACE ${KC_GOMP_A} Threads::Threads)
  set(KC_OPENMP "$<IF:$<BOOL:$<TARGET_PROPERTY:KC_STATIC_DEPS>>,kc_static_openmp,OpenMP::OpenMP_C>")
else()
  set(KC_OPENMP OpenMP::OpenMP_C)
endif()

# kc_add_libs(SUFFIX FLAGS...): the layer libraries, once per build flavour; kc_sim${SUFFIX}
# is all of them (what the command-line tool and the tests link).
function(kc_add_libs suffix)
  add_library(kc_model${suffix} STATIC ${KC_MODEL_SOURCES})
  target_include_directories(kc_model${suffix} PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/include)
  target_compile_options(kc_model${suffix} PRIVATE ${KC_WARNINGS} ${ARGN})
  target_link_libraries(kc_model${suffix} PUBLIC ${KC_GSL} m)
  target_link_options(kc_model${suffix} INTERFACE ${ARGN})
  add_library(kc_engine${suffix} STATIC ${KC_ENGINE_SOURCES})
  target_compile_options(kc_engine${suffix} PRIVATE ${KC_WARNINGS} ${ARGN})
  target_link_libraries(kc_engine${suffix} PUBLIC kc_model${suffix} ${KC_ODE})
  add_library(kc_io${suffix} STATIC ${KC_IO_SOURCES})
  add_dependencies(kc_io${suffix} kc_viewer)
  target_compile_options(kc_io${suffix} PRIVATE ${KC_WARNINGS} ${ARGN})
  target_link_libraries(kc_io${suffix} PUBLIC kc_engine${suffix} ${KC_LIBCONFIG} ${KC_JANSSON}
                        ${KC_NETTLE} ${KC_CSV})
  target_include_directories(kc_io${suffix} PRIVATE ${CSV_INCLUDE_DIR})
  target_compile_definitions(kc_io${suffix} PRIVATE KC_ODE_VERSION="${ODE_VERSION}")
  add_dependencies(kc_io${suffix} kc_git_revision)
  add_library(kc_study${suffix} STATIC ${KC_STUDY_SOURCES})
  target_compile_options(kc_study${suffix} PRIVATE ${KC_WARNINGS} ${ARGN})
  target_link_libraries(kc_study${suffix} PUBLIC kc_io${suffix} ${KC_OPENMP})
  add_library(kc_sim${suffix} INTERFACE)
  target_link_libraries(kc_sim${suffix} INTERFACE kc_study${suffix})
  add_library(kc_plot${suffix} STATIC ${KC_PLOT_SOURCES})
  target_compile_options(kc_plot${suffix} PRIVATE ${KC_WARNINGS} ${ARGN})
  target_link_libraries(kc_plot${suffix} PUBLIC kc_study${suffix} PkgConfig::PLPLOT)
endfunction()

# kc_add_crawl(SUFFIX FLAGS...): crawl${SUFFIX}, crawl-mpi${SUFFIX} and the plot module
# kcrawl_plot${SUFFIX}.so beside them. The module's references to the layers resolve against
# the executable that loads it (its kc_* symbols are exported); it links only PLplot.
# An installed crawl finds the plot module in LIBDIR/kcrawl, searched relative to its own
# directory (sim/cli/companion.h): the install rules put kcrawl_plot.so there.
include(GNUInstallDirs)
file(RELATIVE_PATH KC_COMPANION_LIBDIR ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR}/kcrawl)
function(kc_add_crawl suffix)
  set(names -DKC_MPI_EXE="crawl-mpi${suffix}" -DKC_PLOT_MODULE_FILE="kcrawl_plot${suffix}.so"
            -DKC_COMPANION_LIBDIR="${KC_COMPANION_LIBDIR}/")
  add_executable(crawl${suffix} ${KC_CLI_SOURCES} sim/cli/sweep_serial.c)
  add_executable(crawl-mpi${suffix} ${KC_CLI_SOURCES} sim/cli/sweep_mpi.c)
  target_link_libraries(crawl-mpi${suffix} PRIVATE MPI::MPI_C)
  foreach(t crawl${suffix} crawl-mpi${suffix})
    target_compile_options(${t} PRIVATE ${KC_WARNINGS} ${ARGN})
    target_compile_definitions(${t} PRIVATE ${names})
    target_link_libraries(${t} PRIVATE kc_sim${suffix} ${CMAKE_DL_LIBS})
    target_link_options(${t} PRIVATE -Wl,--export-dynamic-symbol=kc_*)
  endforeach()
  add_library(kcrawl_plot${suffix} MODULE ${KC_PLOT_SOURCES} sim/cli/plot_module.c)
  set_target_properties(kcrawl_plot${suffix} PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden)
  target_compile_options(kcrawl_plot${suffix} PRIVATE ${KC_WARNINGS} ${ARGN})
  target_include_directories(kcrawl_plot${suffix} PRIVATE ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/include
                             $<TARGET_PROPERTY:PkgConfig::GSL,INTERFACE_INCLUDE_DIRECTORIES>
                             $<TARGET_PROPERTY:PkgConfig::ODE,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(kcrawl_plot${suffix} PRIVATE PkgConfig::PLPLOT)
  target_link_options(kcrawl_plot${suffix} PRIVATE ${ARGN})
  add_dependencies(crawl${suffix} kcrawl_plot${suffix} crawl-mpi${suffix})
endfunction()

kc_add_libs("")
kc_add_crawl("")
# crawl and crawl-mpi link the archives (KC_STATIC_DEPS above); the sanitized flavour keeps
# the shared libraries (ASan instruments only what is compiled with it, and the archives'
# code is not).
set_target_properties(crawl crawl-mpi PROPERTIES KC_STATIC_DEPS ON)
# ... and libgcc (-static-libgcc; libgcc_s was one of the libraries loaded at start-up), and
# no PIE (-no-pie: without it the loader applies ~1 950 relative relocations at every start,
# writing pages it then has to copy). README "Start-up time" has the measurements.
if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
  target_link_options(crawl PRIVATE -static-libgcc -no-pie)
  target_link_options(crawl-mpi PRIVATE -static-libgcc -no-pie)
endif()

# ---- The library for other programs (sim/kcrawl/kcrawl.h, README "Use from other programs"):
# libkcrawl.so (the layers' objects, position-independent, behind the C API of kcrawl.h alone:
# the layers' own symbols stay hidden), the Python module kcrawl (sim/python; importable from
# build/python), and `cmake --install build --prefix P`: the library, <kcrawl/kcrawl.h> and
# <kcrawl/version.h>, kcrawl.pc, the CMake package kcrawl (target kcrawl::kcrawl), the crawl
# tool and the Python module (P/lib/python3/dist-packages).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set_target_properties(kc_model kc_engine kc_io kc_study PROPERTIES POSITION_INDEPENDENT_CODE ON)
configure_file(sim/kcrawl/kcrawl.h ${CMAKE_BINARY_DIR}/include/kcrawl/kcrawl.h COPYONLY)
add_library(kcrawl SHARED sim/kcrawl/kcrawl.c)
add_library(kcrawl::kcrawl ALIAS kcrawl)
target_compile_options(kcrawl PRIVATE ${KC_WARNINGS})
target_link_libraries(kcrawl PRIVATE kc_sim)
target_link_options(kcrawl PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
target_include_directories(kcrawl PUBLIC $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/include>
                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(kcrawl PROPERTIES VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
set(KC_PY_DIR lib/python3/dist-packages) # under the prefix, Debian's layout
set(KC_PC_DIR ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
set(KC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/kcrawl)
# the installed files find each other relative to themselves (any --prefix at install time)
file(RELATIVE_PATH KC_PC_TO_PREFIX /p/${KC_PC_DIR} /p)
file(RELATIVE_PATH KC_PY_TO_LIB /p/${KC_PY_DIR}/kcrawl /p/${CMAKE_INSTALL_LIBDIR})
configure_file(sim/kcrawl/kcrawl.pc.in ${CMAKE_BINARY_DIR}/kcrawl.pc @ONLY)
configure_file(sim/python/kcrawl/__init__.py ${CMAKE_BINARY_DIR}/python/kcrawl/__init__.py COPYONLY)
configure_file(sim/kcrawl/kcrawl.h ${CMAKE_BINARY_DIR}/python/kcrawl/kcrawl.h COPYONLY) # its cdef
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/python/kcrawl/_paths.py
     CONTENT "LIBRARY = \"$<TARGET_FILE:kcrawl>\"  # the build tree's library\n")
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/python-install/_paths.py
     CONTENT "import os\nLIBRARY = os.path.join(os.path.dirname(os.path.abspath(__file__)), \"${KC_PY_TO_LIB}\", \"$<TARGET_SONAME_FILE_NAME:kcrawl>\")\n")
file(WRITE ${CMAKE_BINARY_DIR}/kcrawlConfig.cmake
     "include(\${CMAKE_CURRENT_LIST_DIR}/kcrawlTargets.cmake)\n")
write_basic_package_version_file(${CMAKE_BINARY_DIR}/kcrawlConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(TARGETS kcrawl EXPORT kcrawlTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${CMAKE_BINARY_DIR}/include/kcrawl/kcrawl.h ${CMAKE_BINARY_DIR}/include/kcrawl/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kcrawl)
install(EXPORT kcrawlTargets NAMESPACE kcrawl:: DESTINATION ${KC_CMAKE_DIR})
install(FILES ${CMAKE_BINARY_DIR}/kcrawlConfig.cmake ${CMAKE_BINARY_DIR}/kcrawlConfigVersion.cmake
        DESTINATION ${KC_CMAKE_DIR})
install(FILES ${CMAKE_BINARY_DIR}/kcrawl.pc DESTINATION ${KC_PC_DIR})
install(TARGETS crawl crawl-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS kcrawl_plot LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/kcrawl) # found by crawl (sim/cli/companion.c)
install(FILES sim/python/kcrawl/__init__.py sim/kcrawl/kcrawl.h ${CMAKE_BINARY_DIR}/python-install/_paths.py
        DESTINATION ${KC_PY_DIR}/kcrawl)
# ---- end of the library block

if(KC_SANITIZE_TESTS)
  kc_add_libs("_san" ${KC_SAN_FLAGS})
  kc_add_crawl("_san" ${KC_SAN_FLAGS})
endif()

if(KC_FUZZ)
  kc_add_libs("_fuzz" ${KC_FUZZ_FLAGS})
endif()

add_subdirectory(tests/bench) # build/bench_path, bench_run, bench_sweep, bench_table

enable_testing()
add_subdirectory(tests)
if(KC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
