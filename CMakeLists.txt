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

# Link-time optimisation in optimised builds: the parts call each other's small functions (band_of,
# light_term, ...) per pixel, which only the link can inline. No floating-point result changes with it
# (IEEE single precision everywhere, -ffp-contract=off, no fused multiply-add in the instruction set).
# (Release only: the sanitizer and fuzzing builds, RelWithDebInfo, keep their faster links.)
option(CELBOUND_LTO "Link-time optimisation in Release builds" ON)
if(CELBOUND_LTO AND CMAKE_BUILD_TYPE STREQUAL "Release")
  include(CheckIPOSupported)
  check_ipo_supported(RESULT celbound_ipo OUTPUT celbound_ipo_output LANGUAGES CXX)
  if(celbound_ipo)
    set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
  else()
    message(STATUS "celbound: no link-time optimisation (${celbound_ipo_output})")
  endif()
endif()

find_package(glm REQUIRED)
find_package(Threads REQUIRED)

# The library, one static target per part of native/src (docs/architecture.md), each linking only the parts
# below it: base, geometry, accel, scene, bounds, lighting, indirect, shade, prune, lines, raster, render.
# Headers: the public API in native/include/celbound; each part's own headers beside its sources.
# tests/core/test_layout.py checks that no part includes a header of a part above it.
add_library(celbound_flags INTERFACE)
target_include_directories(celbound_flags INTERFACE native/include)
target_link_libraries(celbound_flags INTERFACE glm::glm Threads::Threads)
target_compile_options(celbound_flags INTERFACE -ffp-contract=off)
target_compile_definitions(celbound_flags INTERFACE GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)

function(celbound_part name)
  cmake_parse_arguments(PART "" "" "SOURCES;DEPENDS" ${ARGN})
  add_library(celbound_${name} STATIC ${PART_SOURCES})
  target_include_directories(celbound_${name} PRIVATE native/src)
  target_link_libraries(celbound_${name} PUBLIC celbound_flags ${PART_DEPENDS})
  target_compile_options(celbound_${name} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                  -Wno-sign-conversion)
  # Nothing of the library is exported from the extension module: calls between its parts are then direct
  # (not through the procedure linkage table) and the compiler may inline within a part.
  set_target_properties(celbound_${name} PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endfunction()

set(SRC native/src)
celbound_part(base SOURCES ${SRC}/base/thread_pool.cpp)
celbound_part(geometry SOURCES ${SRC}/geometry/cone.cpp ${SRC}/geometry/triangle.cpp DEPENDS celbound_base)
celbound_part(accel SOURCES ${SRC}/accel/bvh.cpp DEPENDS celbound_geometry)
celbound_part(scene SOURCES ${SRC}/scene/alpha.cpp ${SRC}/scene/camera.cpp ${SRC}/scene/light.cpp
              ${SRC}/scene/mesh.cpp ${SRC}/scene/packet.cpp ${SRC}/scene/ray_queries.cpp ${SRC}/scene/scene.cpp
              ${SRC}/scene/surface_points.cpp ${SRC}/scene/texture.cpp DEPENDS celbound_accel)
celbound_part(bounds SOURCES ${SRC}/bounds/float_rounding.cpp ${SRC}/bounds/light_bounds.cpp DEPENDS celbound_scene)
celbound_part(lighting SOURCES ${SRC}/lighting/direct_light.cpp DEPENDS celbound_bounds)
celbound_part(indirect SOURCES ${SRC}/indirect/irradiance_cache.cpp DEPENDS celbound_lighting)
celbound_part(shade SOURCES ${SRC}/shade/direct_screen.cpp ${SRC}/shade/highlight.cpp ${SRC}/shade/shade.cpp
              ${SRC}/shade/tint.cpp ${SRC}/shade/toon.cpp DEPENDS celbound_indirect)
celbound_part(prune SOURCES ${SRC}/prune/hierarchy.cpp ${SRC}/prune/prune.cpp ${SRC}/prune/shaft.cpp
              ${SRC}/prune/shaft_polytope.cpp DEPENDS celbound_shade)
celbound_part(lines SOURCES ${SRC}/lines/hull.cpp ${SRC}/lines/line_style.cpp ${SRC}/lines/outline.cpp
              DEPENDS celbound_prune)
celbound_part(raster SOURCES ${SRC}/raster/raster_setup.cpp ${SRC}/raster/raster_tile.cpp
              ${SRC}/raster/visibility_raster.cpp DEPENDS celbound_lines)
celbound_part(render SOURCES ${SRC}/render/antialias_stage.cpp ${SRC}/render/blend_layers.cpp
              ${SRC}/render/frame_caches.cpp ${SRC}/render/frame_context.cpp ${SRC}/render/lighting_stage.cpp
              ${SRC}/render/lines_stage.cpp ${SRC}/render/region.cpp ${SRC}/render/render.cpp
              ${SRC}/render/shading_stage.cpp ${SRC}/render/spare_buffers.cpp ${SRC}/render/tile_collector.cpp
              ${SRC}/render/validate.cpp
              ${SRC}/render/visibility_stage.cpp
              DEPENDS celbound_raster)
# The whole library: what the bindings, the tests and the fuzzer link.
add_library(celbound INTERFACE)
target_link_libraries(celbound INTERFACE celbound_render)

if(CELBOUND_BUILD_PYTHON)
  find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core native/python/bindings.cpp)
  target_link_libraries(_core PRIVATE celbound)
  target_compile_options(_core PRIVATE -Wall -Wextra)
  install(TARGETS _core LIBRARY DESTINATION celbound)
endif()

if(CELBOUND_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(celbound_tests
    native/tests/test_alpha.cpp
    native/tests/test_bvh.cpp
    native/tests/test_scene_queries.cpp
    native/tests/test_camera.cpp
    native/tests/test_camera_validation.cpp
    native/tests/test_hierarchy.cpp
    native/tests/test_hull.cpp
    native/tests/test_irradiance_cache.cpp
    native/tests/test_direct_light.cpp
    native/tests/test_direct_screen.cpp
    native/tests/test_light.cpp
    native/tests/test_tint.cpp
    native/tests/test_light_bounds.cpp
    native/tests/test_outline.cpp
    native/tests/test_packet.cpp
    native/tests/test_prune.cpp
    native/tests/test_raster.cpp
    native/tests/test_render.cpp
    native/tests/test_shade.cpp
    native/tests/test_shaft.cpp
    native/tests/test_shaft_polytope.cpp
    native/tests/test_spare_buffers.cpp
    native/tests/test_texture.cpp
    native/tests/test_thread_pool.cpp
    native/tests/test_tile_progress.cpp
    native/tests/test_toon.cpp
    native/tests/test_triangle.cpp
  )
  target_link_libraries(celbound_tests PRIVATE celbound GTest::gtest GTest::gtest_main)
  target_include_directories(celbound_tests PRIVATE native/src)  # white-box tests: each part's own headers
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
# Both also fill new pixels with NaN / 0xA5 (pixel_buffer.hpp), so a pixel a stage forgets to write shows.
if(CELBOUND_SANITIZE)
  target_compile_options(celbound_flags INTERFACE ${CELBOUND_SANITIZER_FLAGS})
  target_compile_definitions(celbound_flags INTERFACE CELBOUND_POISON_PIXELS)
  target_link_options(celbound_flags INTERFACE ${CELBOUND_SANITIZER_FLAGS})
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
  target_compile_options(celbound_flags INTERFACE ${CELBOUND_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)
  target_compile_definitions(celbound_flags INTERFACE CELBOUND_POISON_PIXELS)
  target_link_options(celbound_flags INTERFACE ${CELBOUND_FUZZ_FLAGS})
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
