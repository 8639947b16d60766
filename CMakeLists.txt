cmake_minimum_required(VERSION 3.20)
project(meshres VERSION 0.1.0 LANGUAGES CXX)

# Project-wide settings live on targets; nothing is forced on a parent project
# (one that add_subdirectory()s meshres gets the libraries, and the tests,
# tools and install rules only if it asks for them).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(MESHRES_TOP_LEVEL ON)
else()
  set(MESHRES_TOP_LEVEL OFF)
endif()
if(MESHRES_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MESHRES_BUILD_TESTS "Build the doctest suite" ${MESHRES_TOP_LEVEL})
option(MESHRES_BUILD_TOOLS "Build the meshres CLI, generators and benchmarks" ${MESHRES_TOP_LEVEL})
option(MESHRES_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(MESHRES_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(MESHRES_INSTALL "Generate install rules and the meshres CMake package" ${MESHRES_TOP_LEVEL})

include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(zstd REQUIRED)
find_package(draco REQUIRED)
# tinygltf is compiled into meshres_core (core/io/tinygltf_impl.cpp, with our
# own defines); the package is found for its header only, its .so is not linked.
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(meshres_warnings INTERFACE)
target_compile_options(meshres_warnings INTERFACE -Wall -Wextra -Wpedantic)
# GCC 12's basic-block (SLP) vectorizer folds double(float(x)) on vector lanes
# back to x: a collapse's position, rounded to float32, was then checked
# unrounded, and a degenerate face got through (core/geometry/float_store.h
# has the four-line case). Loop vectorization is not affected. Our own
# targets only (PRIVATE everywhere).
# MESHRES_SLP_SOURCES are vectorized all the same, because they measured
# slower without: the normalizer by 17% (bench_normalize on the 1M-triangle
# sphere, median of 6: 3.67 s against 3.14) and the Hausdorff measure by 13%
# (the same sphere, 5.25-5.78 s against 4.45-5.15, 6 runs each). Their
# float32 roundings go through stored_float() (float_store.h); surface_mesh.cpp,
# bvh.cpp and hausdorff.cpp have none. The later flag wins.
# tests/test_float_store.cpp is built the same way and checks the rounding.
set(MESHRES_SLP_SOURCES core/normalize/shape_change.cpp core/normalize/normalizer.cpp core/surface_mesh.cpp
    core/geometry/bvh.cpp core/metrics/hausdorff.cpp)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(meshres_warnings INTERFACE -fno-tree-slp-vectorize)
  set_source_files_properties(${MESHRES_SLP_SOURCES} tests/test_float_store.cpp PROPERTIES COMPILE_OPTIONS -ftree-slp-vectorize)
endif()
if(MESHRES_SANITIZE)
  target_compile_options(meshres_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(meshres_warnings INTERFACE -fsanitize=address,undefined)
endif()

# ---- core library ------------------------------------------------------------
add_library(meshres_core
  # mesh
  core/mesh_arrays.cpp
  core/surface_mesh.cpp
  core/mesh_builder.cpp
  # io
  core/io/atomic_file.cpp
  core/io/mesh_io.cpp
  core/io/read_obj.cpp
  core/io/read_off.cpp
  core/io/read_ply.cpp
  core/io/read_stl.cpp
  core/io/write_mesh.cpp
  core/io/draco_io.cpp
  core/io/gltf_read.cpp
  core/io/gltf_write.cpp
  core/io/tinygltf_impl.cpp
  core/repair.cpp
  # metrics
  core/geometry/bvh.cpp
  core/geometry/vertex_normals.cpp
  core/metrics/edge_stats.cpp
  core/metrics/topology.cpp
  core/metrics/quality.cpp
  core/metrics/hausdorff.cpp
  core/metrics/histogram_svg.cpp
  # normalizer
  core/normalize/shape_change.cpp
  core/normalize/normalizer.cpp
  # op log
  core/oplog/op_log.cpp
  # hierarchy
  core/hierarchy/hierarchy.cpp
  # export
  core/export/lod_export.cpp
)
# Headers are included by their path in the project ("core/io/mesh_io.h");
# installed, they sit under include/meshres/.
target_include_directories(meshres_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/meshres>)
set_target_properties(meshres_core PROPERTIES EXPORT_NAME core)
add_library(meshres::core ALIAS meshres_core)
target_compile_features(meshres_core PUBLIC cxx_std_20)
target_link_libraries(meshres_core PUBLIC Eigen3::Eigen PRIVATE draco::draco nlohmann_json::nlohmann_json meshres_warnings)
# normalize() promises the same output on every platform: no contraction
# into FMA (aarch64 compilers fuse a·b + c by default; x86-64 needs -mfma).
target_compile_options(meshres_core PRIVATE -ffp-contract=off)
get_target_property(MESHRES_TINYGLTF_INCLUDE TinyGLTF::TinyGLTF INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(meshres_core SYSTEM PRIVATE ${MESHRES_TINYGLTF_INCLUDE})
# tiny_gltf.h is third-party code: keep our warning flags off its implementation.
set_source_files_properties(core/io/tinygltf_impl.cpp PROPERTIES COMPILE_OPTIONS "-w")

# ---- progressive stream --------------------------------------------------------
find_library(XXHASH_LIBRARY xxhash REQUIRED)
# Debian's libxxhash-dev has no CMake package: the found file here, the
# library by name (-lxxhash) for users of the installed package.
add_library(meshres_xxhash INTERFACE)
target_link_libraries(meshres_xxhash INTERFACE $<BUILD_INTERFACE:${XXHASH_LIBRARY}> $<INSTALL_INTERFACE:xxhash>)
add_library(meshres_stream
  stream/container.cpp
  stream/section_dictionaries.cpp
  stream/replay_mesh.cpp
  stream/records.cpp
  stream/base_codec.cpp
  stream/schedule.cpp
  stream/vertex_cells.cpp
  stream/writer.cpp
  stream/reader.cpp
  stream/replayer.cpp
)
target_link_libraries(meshres_stream PUBLIC meshres_core PRIVATE zstd::libzstd_shared meshres_xxhash meshres_warnings)
set_target_properties(meshres_stream PROPERTIES EXPORT_NAME stream)
# With BUILD_SHARED_LIBS: libmeshres_core.so.0.1 (0.x: a minor version may break the ABI).
set_target_properties(meshres_core meshres_stream PROPERTIES VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
add_library(meshres::stream ALIAS meshres_stream)
# Predictions are computed in floating point by writer and reader alike:
# no contraction into FMA, so that every build rounds the same way.
target_compile_options(meshres_stream PRIVATE -ffp-contract=off)

if(MESHRES_BUILD_TOOLS)
  find_package(CLI11 REQUIRED)
  # ---- synthetic data generators (the paper's four kinds of data) ----------
  # Static even with BUILD_SHARED_LIBS: the CLI's and the tests' own code, never installed.
  add_library(meshres_generators STATIC
    tools/generators/cube.cpp
    tools/generators/blob.cpp
    tools/generators/range_image.cpp
    tools/generators/terrain.cpp
    tools/generators/sphere.cpp
  )
  target_include_directories(meshres_generators PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(meshres_generators PUBLIC meshres_core PRIVATE meshres_warnings)

  # ---- the CLI --------------------------------------------------------------
  add_executable(meshres
    tools/meshres/main.cpp
    tools/meshres/cli_util.cpp
    tools/meshres/cmd_normalize.cpp
    tools/meshres/cmd_stats.cpp
    tools/meshres/cmd_sample.cpp
    tools/meshres/cmd_hierarchy.cpp
    tools/meshres/cmd_stream.cpp
    tools/meshres/cmd_export.cpp
    tools/meshres/stream_levels.cpp
  )
  target_link_libraries(meshres PRIVATE meshres_core meshres_stream meshres_generators CLI11::CLI11 nlohmann_json::nlohmann_json
                                        meshres_warnings)

  # ---- benchmarks -------------------------------------------------------------
  add_executable(bench_normalize tools/bench/bench_normalize.cpp)
  target_link_libraries(bench_normalize PRIVATE meshres_core meshres_generators meshres_warnings)
  add_executable(bench_stream tools/bench/bench_stream.cpp)
  target_link_libraries(bench_stream PRIVATE meshres_core meshres_stream meshres_generators meshres_warnings)
  add_executable(bench_hierarchy tools/bench/bench_hierarchy.cpp)
  target_link_libraries(bench_hierarchy PRIVATE meshres_core meshres_generators meshres_warnings)
  target_compile_definitions(bench_hierarchy PRIVATE MESHRES_SHARED_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared/data")
  add_executable(bench_export tools/bench/bench_export.cpp)
  target_link_libraries(bench_export PRIVATE meshres_core meshres_stream meshres_warnings)
  # Writes stream/section_dictionaries.inc (run it by hand when a section's coding changes).
  add_executable(train_dictionaries tools/dictionaries/train_dictionaries.cpp)
  target_link_libraries(train_dictionaries PRIVATE meshres_core meshres_stream meshres_generators zstd::libzstd_shared meshres_warnings)
  add_executable(stream_anatomy tools/bench/stream_anatomy.cpp)
  target_link_libraries(stream_anatomy PRIVATE meshres_stream meshres_warnings)
  add_executable(bench_edge_queue tools/bench/bench_edge_queue.cpp)
  target_link_libraries(bench_edge_queue PRIVATE meshres_core meshres_warnings)
  add_executable(resolution_feasibility tools/bench/resolution_feasibility.cpp)
  target_link_libraries(resolution_feasibility PRIVATE meshres_core meshres_warnings)
endif()

if(MESHRES_BUILD_FUZZERS)
  add_executable(fuzz_mesh_pipeline tools/fuzz/fuzz_mesh_pipeline.cpp)
  target_compile_options(fuzz_mesh_pipeline PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_mesh_pipeline PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_mesh_pipeline PRIVATE meshres_core)
  if(NOT MESHRES_BUILD_TOOLS)
    message(FATAL_ERROR "MESHRES_BUILD_FUZZERS needs MESHRES_BUILD_TOOLS (fuzz_stream_records uses the generators)")
  endif()
  add_executable(fuzz_stream_records tools/fuzz/fuzz_stream_records.cpp)
  target_compile_options(fuzz_stream_records PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_stream_records PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_stream_records PRIVATE meshres_stream meshres_generators meshres_core)
  add_executable(fuzz_stream_bytes tools/fuzz/fuzz_stream_bytes.cpp)
  target_compile_options(fuzz_stream_bytes PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_stream_bytes PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_stream_bytes PRIVATE meshres_stream meshres_core)
  add_executable(fuzz_base tools/fuzz/fuzz_base.cpp)
  target_compile_options(fuzz_base PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_base PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_base PRIVATE meshres_stream meshres_core)
  target_compile_options(meshres_stream PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  # The library itself is instrumented too, so the fuzzer sees its coverage;
  # whatever else links it (CLI, tests, benchmarks) then needs the runtimes.
  target_compile_options(meshres_core PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  target_link_options(meshres_core INTERFACE -fsanitize=address,undefined)
endif()

# ---- install: find_package(meshres) gives meshres::core and meshres::stream ----
if(MESHRES_INSTALL)
  include(CMakePackageConfigHelpers)
  # meshres_warnings and meshres_xxhash go along: the static libraries name
  # them as link-only dependencies (they carry no compile flags to users).
  install(TARGETS meshres_core meshres_stream meshres_warnings meshres_xxhash EXPORT meshresTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY core stream DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/meshres
          FILES_MATCHING PATTERN "*.h" PATTERN "tinygltf_config.h" EXCLUDE)
  if(MESHRES_BUILD_TOOLS)
    # Shared libraries are found next to the installed CLI, wherever the prefix is.
    file(RELATIVE_PATH MESHRES_BIN_TO_LIB /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
    set_target_properties(meshres PROPERTIES INSTALL_RPATH "$ORIGIN/${MESHRES_BIN_TO_LIB}")
    install(TARGETS meshres RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
  set(MESHRES_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/meshres)
  install(EXPORT meshresTargets NAMESPACE meshres:: DESTINATION ${MESHRES_CMAKE_DIR})
  # The libraries are static by default: their private dependencies are
  # found again where the package is used.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/meshresConfig.cmake.in [[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.3 NO_MODULE)
find_dependency(zstd)
find_dependency(draco)
find_dependency(nlohmann_json 3)
include("${CMAKE_CURRENT_LIST_DIR}/meshresTargets.cmake")
check_required_components(meshres)
]])
  configure_package_config_file(${CMAKE_CURRENT_BINARY_DIR}/meshresConfig.cmake.in
                                ${CMAKE_CURRENT_BINARY_DIR}/meshresConfig.cmake INSTALL_DESTINATION ${MESHRES_CMAKE_DIR})
  # 0.x: a minor version may change the API.
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/meshresConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/meshresConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/meshresConfigVersion.cmake
          DESTINATION ${MESHRES_CMAKE_DIR})
  # pkg-config, for builds without CMake: `pkg-config --cflags --libs meshres`
  # (plus -std=c++20). The prefix is found from the file's own place, so
  # `cmake --install --prefix` can put it anywhere; the dependencies are
  # public because the libraries are static.
  file(RELATIVE_PATH MESHRES_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
  string(REGEX REPLACE "/$" "" MESHRES_PC_TO_PREFIX "${MESHRES_PC_TO_PREFIX}")
  set(MESHRES_PC_LIBS_EXTRA "")
  if(MESHRES_SANITIZE OR MESHRES_BUILD_FUZZERS)
    set(MESHRES_PC_LIBS_EXTRA " -fsanitize=address,undefined") # the libraries need the runtimes
  endif()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/meshres.pc.in [[
prefix=${pcfiledir}/@MESHRES_PC_TO_PREFIX@
libdir=${prefix}/@CMAKE_INSTALL_LIBDIR@
includedir=${prefix}/@CMAKE_INSTALL_INCLUDEDIR@

Name: meshres
Description: Resolution control of triangle meshes (Johnson & Hebert 1998) and progressive streams
Version: @PROJECT_VERSION@
Requires: eigen3 draco libzstd libxxhash
Libs: -L${libdir} -lmeshres_stream -lmeshres_core@MESHRES_PC_LIBS_EXTRA@
Cflags: -I${includedir}/meshres
]])
  configure_file(${CMAKE_CURRENT_BINARY_DIR}/meshres.pc.in ${CMAKE_CURRENT_BINARY_DIR}/meshres.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/meshres.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endif()

if(MESHRES_BUILD_TESTS)
  find_package(doctest REQUIRED)
  enable_testing()
  add_executable(meshres_tests
    tests/main.cpp
    tests/test_surface_mesh.cpp
    tests/test_io.cpp
    tests/test_repair.cpp
    tests/test_metrics.cpp
    tests/test_geometry.cpp
    tests/test_float_store.cpp
    tests/test_generators.cpp
    tests/test_normalizer.cpp
    tests/test_shared_meshes.cpp
    tests/test_cli.cpp
    tests/test_op_log.cpp
    tests/test_hierarchy.cpp
    tests/test_stream.cpp
    tests/test_base_codec.cpp
    tests/test_container.cpp
    tests/test_records.cpp
    tests/test_replay_mesh.cpp
    tests/test_schedule.cpp
    tests/test_vertex_cells.cpp
    tests/test_export.cpp
  )
  target_link_libraries(meshres_tests PRIVATE meshres_core meshres_stream meshres_generators doctest::doctest zstd::libzstd_shared
                                              nlohmann_json::nlohmann_json meshres_warnings)
  target_compile_definitions(meshres_tests PRIVATE
    MESHRES_SHARED_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared/data"
    MESHRES_SAMPLES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/samples"
    MESHRES_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    MESHRES_CLI_PATH="$<TARGET_FILE:meshres>")
  add_test(NAME meshres_tests COMMAND meshres_tests)
  if(MESHRES_INSTALL)
    # The installed package works for a project of its own (tests/consumer).
    add_test(NAME install_and_consume
             COMMAND ${CMAKE_COMMAND} -D BUILD_DIR=${CMAKE_CURRENT_BINARY_DIR} -D WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
                     -D SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -D GENERATOR=${CMAKE_GENERATOR}
                     -D CXX_COMPILER=${CMAKE_CXX_COMPILER} -D BUILD_TYPE=$<CONFIG> -D LIBDIR=${CMAKE_INSTALL_LIBDIR}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/consumer/run.cmake)
  endif()
endif()
