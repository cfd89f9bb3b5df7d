# GoogleTest suites mirroring the source folders, and the CLI's exit-code checks.
add_compile_options(${SPLATCAST_SANITIZE_IO_OPTIONS})
find_package(GTest REQUIRED)

set(SPLATCAST_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Third-party test data (INRIA PLY, BVH)")

# Helpers every suite shares (small demo models, data paths), compiled once.
add_library(splatcast_test_support STATIC core/test_support.cpp core/bvh_rigs.cpp)
target_include_directories(splatcast_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(splatcast_test_support PUBLIC splatcast::core GTest::gtest PRIVATE splatcast::warnings)
target_compile_definitions(splatcast_test_support PUBLIC SPLATCAST_SHARED_DATA="${SPLATCAST_SHARED_DATA}"
                                                         SPLATCAST_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")

# splatcast_test(name sources...): one GoogleTest binary registered as one ctest test.
function(splatcast_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE splatcast_test_support GTest::gtest_main splatcast::warnings)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600)
endfunction()

splatcast_test(test_basics core/test_basics.cpp)
splatcast_test(test_model_file core/test_model_file.cpp)
splatcast_test(test_model_pack core/test_model_pack.cpp)
splatcast_test(test_skeleton core/test_skeleton.cpp)
splatcast_test(test_decoder core/test_decoder.cpp)
splatcast_test(test_rasterizer core/test_rasterizer.cpp)
splatcast_test(test_image core/test_image.cpp)
splatcast_test(test_ply core/test_ply.cpp)
splatcast_test(test_pose_sources core/test_pose_sources.cpp)
splatcast_test(test_bvh_retarget core/test_bvh_retarget.cpp)
splatcast_test(test_demo_avatar core/test_demo_avatar.cpp)

splatcast_test(test_vk_decoder vk/test_gpu_decoder.cpp)
target_link_libraries(test_vk_decoder PRIVATE splatcast::vk)
splatcast_test(test_vk_renderer vk/test_renderer.cpp)
target_link_libraries(test_vk_renderer PRIVATE splatcast::vk)
if(SPLATCAST_SANITIZE)
  # Mesa's lavapipe leaks a few bytes per process from code the Vulkan loader unloads before
  # LeakSanitizer runs (so there are no symbols to suppress by); ASan and UBSan stay on.
  set_tests_properties(test_vk_decoder test_vk_renderer PROPERTIES
                       ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
endif()

splatcast_test(test_diff_raster train/test_diff_raster.cpp)
target_link_libraries(test_diff_raster PRIVATE splatcast::train)
splatcast_test(test_trainer train/test_trainer.cpp)
target_link_libraries(test_trainer PRIVATE splatcast::train)
splatcast_test(test_calibration train/test_calibration.cpp)
target_link_libraries(test_calibration PRIVATE splatcast::train)
splatcast_test(test_video train/test_video.cpp)
target_link_libraries(test_video PRIVATE splatcast::train)
splatcast_test(test_import train/test_import.cpp)
target_link_libraries(test_import PRIVATE splatcast::train)
splatcast_test(test_body_fit train/test_body_fit.cpp)
target_link_libraries(test_body_fit PRIVATE splatcast::train splatcast::mocap)
splatcast_test(test_easymocap train/test_easymocap.cpp)
target_link_libraries(test_easymocap PRIVATE splatcast::train)

splatcast_test(test_protocol server/test_protocol.cpp)
target_link_libraries(test_protocol PRIVATE splatcast::server)
splatcast_test(test_ws_wire server/test_ws_wire.cpp)
target_link_libraries(test_ws_wire PRIVATE splatcast::server)
splatcast_test(test_pose_coding server/test_pose_coding.cpp)
target_link_libraries(test_pose_coding PRIVATE splatcast::protocol)
splatcast_test(test_static_files server/test_static_files.cpp)
target_link_libraries(test_static_files PRIVATE splatcast::server)
splatcast_test(test_server server/test_server.cpp)
target_link_libraries(test_server PRIVATE splatcast::net gRPC::grpc++ nlohmann_json::nlohmann_json)
target_compile_definitions(test_server PRIVATE SPLATCAST_SERVER_BIN="$<TARGET_FILE:splatcast-server>")
add_dependencies(test_server splatcast-server)
splatcast_test(test_hardening server/test_hardening.cpp)
target_link_libraries(test_hardening PRIVATE splatcast::net gRPC::grpc++ nlohmann_json::nlohmann_json)
target_compile_definitions(test_hardening PRIVATE SPLATCAST_SERVER_BIN="$<TARGET_FILE:splatcast-server>")
add_dependencies(test_hardening splatcast-server)
splatcast_test(test_reliability server/test_reliability.cpp)
target_link_libraries(test_reliability PRIVATE splatcast::net gRPC::grpc++ nlohmann_json::nlohmann_json)
target_compile_definitions(test_reliability PRIVATE SPLATCAST_SERVER_BIN="$<TARGET_FILE:splatcast-server>")
add_dependencies(test_reliability splatcast-server)
splatcast_test(test_cluster server/test_cluster.cpp)
target_link_libraries(test_cluster PRIVATE splatcast::net gRPC::grpc++ nlohmann_json::nlohmann_json)
target_compile_definitions(test_cluster PRIVATE SPLATCAST_SERVER_BIN="$<TARGET_FILE:splatcast-server>")
add_dependencies(test_cluster splatcast-server)

splatcast_test(test_landmarks tools/test_landmarks.cpp)
target_link_libraries(test_landmarks PRIVATE splatcast::mocap)
splatcast_test(test_vmc tools/test_vmc.cpp)
target_link_libraries(test_vmc PRIVATE splatcast::mocap splatcast::net nlohmann_json::nlohmann_json)
target_compile_definitions(test_vmc PRIVATE SPLATCAST_SERVER_BIN="$<TARGET_FILE:splatcast-server>"
                                            SPLATCAST_PUBLISH_BIN="$<TARGET_FILE:splatcast-publish>")
add_dependencies(test_vmc splatcast-server splatcast-publish)
splatcast_test(test_recording tools/test_recording.cpp)
target_link_libraries(test_recording PRIVATE splatcast::net splatcast::proto_grpc gRPC::grpc++ nlohmann_json::nlohmann_json)
target_compile_definitions(test_recording PRIVATE SPLATCAST_SERVER_BIN="$<TARGET_FILE:splatcast-server>"
                                                  SPLATCAST_PUBLISH_BIN="$<TARGET_FILE:splatcast-publish>"
                                                  SPLATCAST_CLIENT_BIN="$<TARGET_FILE:splatcast-client>")
add_dependencies(test_recording splatcast-server splatcast-publish splatcast-client)
# Its replay is checked against the recorded timing within 5 ms: alone, not beside a Vulkan test.
set_tests_properties(test_recording PROPERTIES RUN_SERIAL TRUE)

add_test(NAME test_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_cli.sh $<TARGET_FILE:splatcast>
                                    ${SPLATCAST_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(test_cli PROPERTIES TIMEOUT 600)
add_test(NAME test_tools COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_tools.sh ${PROJECT_BINARY_DIR}/bin
                                      ${CMAKE_CURRENT_BINARY_DIR}/tools-work ${CMAKE_CURRENT_SOURCE_DIR}/data)
set_tests_properties(test_tools PROPERTIES TIMEOUT 600)

# The soak: mixed load on one server (tests/soak/soak.cpp). Under ctest only in the sanitizer
# build, for 60 s (bench/soak.sh runs it for 10 minutes).
add_executable(splatcast-soak soak/soak.cpp)
target_link_libraries(splatcast-soak PRIVATE splatcast::net splatcast::core gRPC::grpc++ nlohmann_json::nlohmann_json splatcast::warnings)
target_include_directories(splatcast-soak PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(splatcast-soak splatcast-server)
if(SPLATCAST_SANITIZE)
  # 10 Hz per publisher: the soak's 200 viewers are sanitized clients too, which read about 5,000
  # frames/s on a 2-core machine; at 30 Hz (18,000 frames/s to them) they fall 2 s behind and the
  # server rightly cuts them as slow consumers, which is not what the soak is about.
  add_test(NAME soak COMMAND splatcast-soak --server $<TARGET_FILE:splatcast-server> --work ${CMAKE_CURRENT_BINARY_DIR}/soak
                             --seconds 60 --warmup 15 --rate 10)
  set_tests_properties(soak PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
endif()

if(SPLATCAST_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# The browser client (client-web/): Node unit tests of its modules against the C++ core, the
# generated-code freshness check, and the end-to-end tests in Debian's Chromium. Release build
# only: they exercise programs, not sanitizer instrumentation. Need Node.js and `npm ci`
# (deploy/install-deps.sh does both).
if(NOT SPLATCAST_SANITIZE)
  find_program(NODE_EXECUTABLE node)
  if(NODE_EXECUTABLE)
    # The BVH rigs of tests/core/bvh_rigs.h as files, for the browser's retarget tests.
    add_executable(make_bvh_rigs core/make_bvh_rigs.cpp)
    target_link_libraries(make_bvh_rigs PRIVATE splatcast_test_support splatcast::warnings)
    # The landmark solver's shared fixtures, for its browser twin.
    add_executable(make_landmark_fixtures tools/make_landmark_fixtures.cpp)
    target_link_libraries(make_landmark_fixtures PRIVATE splatcast::mocap nlohmann_json::nlohmann_json splatcast::warnings)
    set(web_env "SPLATCAST_BUILD=${PROJECT_BINARY_DIR}" "SPLATCAST_SHARED_DATA=${SPLATCAST_SHARED_DATA}"
                "SPLATCAST_MAKE_BVH_RIGS=$<TARGET_FILE:make_bvh_rigs>"
                "SPLATCAST_MAKE_LANDMARK_FIXTURES=$<TARGET_FILE:make_landmark_fixtures>")
    add_test(NAME web_codegen COMMAND ${NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/web-codegen.mjs --check)
    add_test(NAME web_unit COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/unit.test.mjs)
    add_test(NAME web_e2e COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/e2e.test.mjs)
    # Camera presence: Chromium's fake camera plays a rendered video to MediaPipe Pose in the page.
    add_test(NAME web_camera COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/camera.test.mjs)
    set_tests_properties(web_unit web_e2e web_camera PROPERTIES ENVIRONMENT "${web_env}" TIMEOUT 900)
    # The browser tests start their own server and Chromium: keep them off the other process tests' cores.
    set_tests_properties(web_e2e web_camera PROPERTIES RUN_SERIAL TRUE)
  else()
    message(FATAL_ERROR "node not found: the browser client's tests need Node.js (run deploy/install-deps.sh)")
  endif()
endif()
