cmake_minimum_required(VERSION 3.24)
project(celbound VERSION 0.1.0 LANGUAGES CXX)

option(CELBOUND_BUILD_PYTHON "Build the Python extension celbound._core" ON)
option(CELBOUND_BUILD_TESTS "Build the C++ unit tests (GoogleTest)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(glm REQUIRED)
find_package(Threads REQUIRED)

add_library(celbound STATIC
  native/src/bvh.cpp
  native/src/camera.cpp
  native/src/cone.cpp
  native/src/hierarchy.cpp
  native/src/highlight.cpp
  native/src/hull.cpp
  native/src/indirect/irradiance_cache.cpp
  native/src/light_bounds.cpp
  native/src/light.cpp
  native/src/mesh.cpp
  native/src/outline.cpp
  native/src/packet.cpp
  native/src/prune.cpp
  native/src/raster/raster_setup.cpp
  native/src/raster/raster_tile.cpp
  native/src/raster/visibility_raster.cpp
  native/src/render.cpp
  native/src/scene.cpp
  native/src/shade.cpp
  native/src/shaft.cpp
  native/src/shaft_polytope.cpp
  native/src/texture.cpp
  native/src/thread_pool.cpp
  native/src/tile_progress.cpp
  native/src/tint.cpp
  native/src/toon.cpp
  native/src/triangle.cpp
)
target_include_directories(celbound PUBLIC native/include PRIVATE native/src)
target_link_libraries(celbound PUBLIC glm::glm Threads::Threads)
# Bit-exact results across runs and (later) between pruned and unpruned paths need IEEE semantics:
# no -ffast-math, no contraction of a*b+c into FMAs that one path would get and another not.
target_compile_options(celbound PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
                                        -ffp-contract=off)
target_compile_options(celbound PUBLIC -ffp-contract=off)
target_compile_definitions(celbound PUBLIC GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)

if(CELBOUND_BUILD_PYTHON)
  find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core native/python/bindings.cpp)
  target_link_libraries(_core PRIVATE celbound)
  target_include_directories(_core PRIVATE native/src)  # indirect/irradiance_cache.hpp for Scene.indirect_light
  target_compile_options(_core PRIVATE -Wall -Wextra)
  install(TARGETS _core LIBRARY DESTINATION celbound)
endif()

if(CELBOUND_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(celbound_tests
    native/tests/test_bvh.cpp
    native/tests/test_camera.cpp
    native/tests/test_hull.cpp
    native/tests/test_irradiance_cache.cpp
    native/tests/test_light.cpp
    native/tests/test_tint.cpp
    native/tests/test_light_bounds.cpp
    native/tests/test_outline.cpp
    native/tests/test_packet.cpp
    native/tests/test_raster.cpp
    native/tests/test_render.cpp
    native/tests/test_shade.cpp
    native/tests/test_shaft.cpp
    native/tests/test_thread_pool.cpp
    native/tests/test_tile_progress.cpp
    native/tests/test_toon.cpp
    native/tests/test_triangle.cpp
  )
  target_link_libraries(celbound_tests PRIVATE celbound GTest::gtest GTest::gtest_main)
  target_include_directories(celbound_tests PRIVATE native/src)  # private headers under test (wide_traversal.hpp)
  # The shared models (tests that use them skip when they are absent).
  target_compile_definitions(celbound_tests PRIVATE CELBOUND_ASSETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared/assets")
  target_compile_options(celbound_tests PRIVATE -Wall -Wextra)
  include(GoogleTest)
  gtest_discover_tests(celbound_tests)
endif()

# Robustness builds (issue #7). Both leave the targets above as they are when OFF.
option(CELBOUND_SANITIZE "Build the library and the C++ tests with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CELBOUND_FUZZ "Build the libFuzzer target celbound_fuzz_render (clang only; ASan + UBSan)" OFF)

# Sanitizer reports must fail the run: UBSan normally prints and goes on, so recovery is turned off.
# float-cast-overflow (a float -> int conversion out of range: undefined behaviour) is part of clang's
# "undefined" group but not GCC's; name it so both compilers check it.
set(CELBOUND_SANITIZER_FLAGS -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
                             -fno-omit-frame-pointer -g)
if(CELBOUND_SANITIZE)
  target_compile_options(celbound PUBLIC ${CELBOUND_SANITIZER_FLAGS})
  target_link_options(celbound PUBLIC ${CELBOUND_SANITIZER_FLAGS})
  # A program that leaks on purpose: scripts/test_sanitizers.sh runs it to learn whether LeakSanitizer
  # works on this machine (it needs ptrace), so that a missing leak check is said, not silently skipped.
  add_executable(celbound_lsan_probe native/fuzz/lsan_probe.cpp)
  target_compile_options(celbound_lsan_probe PRIVATE ${CELBOUND_SANITIZER_FLAGS})
  target_link_options(celbound_lsan_probe PRIVATE ${CELBOUND_SANITIZER_FLAGS})
endif()

if(CELBOUND_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CELBOUND_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(CELBOUND_SANITIZE)
    message(FATAL_ERROR "CELBOUND_FUZZ already builds with ASan + UBSan: leave CELBOUND_SANITIZE off")
  endif()
  # The library gets coverage instrumentation (fuzzer-no-link) and the sanitizers; the target links libFuzzer.
  set(CELBOUND_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  target_compile_options(celbound PUBLIC ${CELBOUND_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)
  target_link_options(celbound PUBLIC ${CELBOUND_FUZZ_FLAGS})
  add_executable(celbound_fuzz_render native/fuzz/fuzz_render.cpp)
  target_link_libraries(celbound_fuzz_render PRIVATE celbound)
  target_compile_options(celbound_fuzz_render PRIVATE -fsanitize=fuzzer -Wall -Wextra)
  target_link_options(celbound_fuzz_render PRIVATE -fsanitize=fuzzer)
endif()

if(CELBOUND_BUILD_TESTS AND NOT CELBOUND_FUZZ)
  # The fuzz target without libFuzzer, run over the seed corpus as a test (so also under CELBOUND_SANITIZE).
  add_executable(celbound_fuzz_replay native/fuzz/fuzz_render.cpp native/fuzz/replay_main.cpp)
  target_link_libraries(celbound_fuzz_replay PRIVATE celbound)
  add_test(NAME fuzz_corpus_replay COMMAND celbound_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/native/fuzz/corpus)
endif()
