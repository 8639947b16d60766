# The test install_and_consume: installs the build tree into a fresh prefix,
# builds tests/consumer against it with find_package(meshres), and again
# with the compiler alone and pkg-config's flags, and runs both builds of
# the example on a bundled sample. Called by CTest with -D BUILD_DIR,
# WORK_DIR, SOURCE_DIR, GENERATOR, CXX_COMPILER, BUILD_TYPE, LIBDIR.
file(REMOVE_RECURSE ${WORK_DIR})
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}")
  endif()
  message(STATUS "${what}: ok\n${out}")
endfunction()
run("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
run("configure the consumer" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/build -G ${GENERATOR}
    -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix
    -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
run("build the consumer" ${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run("run the example" ${WORK_DIR}/build/meshres_example ${SOURCE_DIR}/samples/fandisk.off)

# Without CMake: the compiler, `pkg-config --cflags --libs meshres`.
find_program(PKG_CONFIG NAMES pkg-config pkgconf REQUIRED)
set(ENV{PKG_CONFIG_PATH} ${WORK_DIR}/prefix/${LIBDIR}/pkgconfig)
execute_process(COMMAND ${PKG_CONFIG} --cflags --libs meshres RESULT_VARIABLE rc OUTPUT_VARIABLE flags
                ERROR_VARIABLE flags OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pkg-config meshres failed (${rc}):\n${flags}")
endif()
separate_arguments(flags UNIX_COMMAND "${flags}")
run("build with pkg-config" ${CXX_COMPILER} -std=c++20 -O1 ${SOURCE_DIR}/tests/consumer/example.cpp ${flags}
    -o ${WORK_DIR}/meshres_example_pc)
run("run the pkg-config build" ${WORK_DIR}/meshres_example_pc ${SOURCE_DIR}/samples/fandisk.off)
