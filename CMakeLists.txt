cmake_minimum_required(VERSION 3.10)
project(racecar_mcl CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra)

option(MCL_NATIVE "Compile with -march=native (faster, not portable to other CPUs)" OFF)
if(MCL_NATIVE)
  add_compile_options(-march=native)
endif()

# Sanitizers (make test-asan / make test-tsan, docs/sanitizers.md): for every target below.
# address: AddressSanitizer + LeakSanitizer + UndefinedBehaviorSanitizer, any finding fatal;
# thread: ThreadSanitizer. Use with RelWithDebInfo (the Makefile does) for line numbers.
set(MCL_SANITIZE "" CACHE STRING "Sanitizer build: empty, address or thread")
set_property(CACHE MCL_SANITIZE PROPERTY STRINGS "" address thread)
if(MCL_SANITIZE STREQUAL "address")
  set(MCL_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined)
elseif(MCL_SANITIZE STREQUAL "thread")
  set(MCL_SANITIZE_FLAGS -fsanitize=thread)
elseif(NOT MCL_SANITIZE STREQUAL "")
  message(FATAL_ERROR "MCL_SANITIZE must be empty, address or thread, not '${MCL_SANITIZE}'")
endif()
if(MCL_SANITIZE_FLAGS)
  add_compile_options(${MCL_SANITIZE_FLAGS} -fno-omit-frame-pointer -g)
  add_link_options(${MCL_SANITIZE_FLAGS})
endif()

set(ROS_COMPONENTS roscpp nodelet pluginlib tf2 tf2_ros sensor_msgs nav_msgs geometry_msgs
  std_msgs std_srvs diagnostic_msgs dynamic_reconfigure tf2_msgs rosgraph_msgs rosbag)
find_package(catkin REQUIRED COMPONENTS ${ROS_COMPONENTS} message_generation)
# The Python tools' package python/racecar_mcl (setup.py); before generate_messages().
catkin_python_setup()
add_message_files(FILES PoseError.msg FilterStatus.msg)
generate_messages(DEPENDENCIES std_msgs)
generate_dynamic_reconfigure_options(cfg/MCL.cfg)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost REQUIRED COMPONENTS program_options)  # the tools' command lines

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES racecar_mcl_core racecar_mcl_sim racecar_mcl_ros racecar_mcl_nodelets
  CATKIN_DEPENDS ${ROS_COMPONENTS} message_runtime
  DEPENDS EIGEN3 OpenCV
)

# ---------------------------------------------------------------------------------------------
# The ROS-free core: Eigen, OpenCV and yaml-cpp only (test/check_core_ros_free.sh keeps it so).
add_library(racecar_mcl_core
  src/core/param_source.cpp
  src/core/param_table.cpp
  src/core/occupancy_grid.cpp
  src/core/map_loader.cpp
  src/core/thread_pool.cpp
  src/core/obstacle_mask.cpp
  src/core/raycaster.cpp
  src/core/bresenham.cpp
  src/core/ray_marching.cpp
  src/core/cddt.cpp
  src/core/pcddt.cpp
  src/core/lut.cpp
  src/core/tiled_lut.cpp
  src/core/motion_models.cpp
  src/core/odometry_motion_model.cpp
  src/core/gaussian_motion_model.cpp
  src/core/slip_motion_model.cpp
  src/core/scan.cpp
  src/core/deskew.cpp
  src/core/sensor_models.cpp
  src/core/beam_model.cpp
  src/core/beam_calibration.cpp
  src/core/distance_field.cpp
  src/core/likelihood_field_model.cpp
  src/core/resampling.cpp
  src/core/estimation.cpp
  src/core/particle_filter.cpp
  src/core/map_bundle.cpp
  src/core/map_bundle_build.cpp
  src/core/update_policy.cpp
  src/core/recovery.cpp
  src/core/localizer_options.cpp
  src/core/localizer_core.cpp
  src/core/pose_buffer.cpp
  src/core/odometry_path.cpp
)
target_include_directories(racecar_mcl_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  ${EIGEN3_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(racecar_mcl_core PUBLIC ${OpenCV_LIBS} yaml-cpp Threads::Threads)

# --- simulator core (issue #5) ---------------------------------------------------------------
# ROS-free like racecar_mcl_core: vehicle model, route follower, odometry noise, lidar.
add_library(racecar_mcl_sim
  src/sim/vehicle.cpp
  src/sim/slip.cpp
  src/sim/speed_profile.cpp
  src/sim/pure_pursuit.cpp
  src/sim/odometry_noise.cpp
  src/sim/lidar_sim.cpp
  src/sim/simulation.cpp
  src/sim/pose_error.cpp
  src/sim/metrics.cpp
)
target_link_libraries(racecar_mcl_sim PUBLIC racecar_mcl_core)
# --- end of simulator core -------------------------------------------------------------------

# ---------------------------------------------------------------------------------------------
# ROS glue: parameters, conversions, the localizer; the nodelet and the standalone node.
add_library(racecar_mcl_ros
  src/ros/param_read.cpp
  src/ros/params.cpp
  src/ros/conversions.cpp
  src/ros/scan_input.cpp
  src/ros/localizer.cpp
  src/ros/localizer_mailbox.cpp
  src/ros/localizer_inputs.cpp
  src/ros/localizer_outputs.cpp
  src/ros/localizer_diagnostics.cpp
  src/ros/localizer_map_loader.cpp
  src/ros/sim_params.cpp
  src/ros/simulator.cpp
  src/ros/evaluator.cpp
  src/ros/bag_replay.cpp
  src/ros/bag_io.cpp
  src/ros/sim_bag.cpp
  src/ros/sim_messages.cpp
)
target_include_directories(racecar_mcl_ros PUBLIC ${catkin_INCLUDE_DIRS})
target_link_libraries(racecar_mcl_ros racecar_mcl_core racecar_mcl_sim yaml-cpp ${catkin_LIBRARIES})
add_dependencies(racecar_mcl_ros ${PROJECT_NAME}_gencfg ${PROJECT_NAME}_generate_messages_cpp)
target_include_directories(racecar_mcl_ros PUBLIC ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION})
add_library(racecar_mcl_nodelets src/ros/nodelets.cpp)
target_link_libraries(racecar_mcl_nodelets racecar_mcl_ros)
add_executable(localizer_node src/ros/localizer_node.cpp)
target_link_libraries(localizer_node racecar_mcl_ros)

# ---------------------------------------------------------------------------------------------
# Tools (benchmarks); `rosrun racecar_mcl <tool>` finds them.
# Their command lines (--help, exit code 2 on a bad one): src/tools/command_line.h.
add_library(racecar_mcl_tool_cli STATIC src/tools/command_line.cpp src/tools/bench_util.cpp)
target_link_libraries(racecar_mcl_tool_cli PUBLIC Boost::program_options)
add_executable(raycast_bench src/tools/raycast_bench.cpp)
target_link_libraries(raycast_bench racecar_mcl_core racecar_mcl_tool_cli)
add_executable(mcl_bench src/tools/mcl_bench.cpp)
target_link_libraries(mcl_bench racecar_mcl_core racecar_mcl_tool_cli)
add_executable(mcl_replay src/tools/mcl_replay.cpp)
target_link_libraries(mcl_replay racecar_mcl_ros racecar_mcl_tool_cli)
add_executable(mcl_params src/tools/mcl_params.cpp)
target_link_libraries(mcl_params racecar_mcl_ros racecar_mcl_tool_cli)
add_executable(global_bench src/tools/global_bench.cpp)
target_link_libraries(global_bench racecar_mcl_sim racecar_mcl_tool_cli)
add_executable(map_scale_bench src/tools/map_scale_bench.cpp)
target_link_libraries(map_scale_bench racecar_mcl_sim racecar_mcl_tool_cli)
add_executable(racing_bench src/tools/racing_bench.cpp)
target_link_libraries(racing_bench racecar_mcl_sim racecar_mcl_tool_cli)
add_executable(sim_bench src/tools/sim_bench.cpp)
target_link_libraries(sim_bench racecar_mcl_sim racecar_mcl_tool_cli)
add_executable(sim_to_bag src/tools/sim_to_bag.cpp)
target_link_libraries(sim_to_bag racecar_mcl_ros racecar_mcl_tool_cli)
add_executable(mcl_calibrate src/tools/mcl_calibrate.cpp src/tools/calibration_bag.cpp)
target_link_libraries(mcl_calibrate racecar_mcl_ros racecar_mcl_tool_cli)
add_executable(latency_bench src/tools/latency_bench.cpp)
target_link_libraries(latency_bench racecar_mcl_ros racecar_mcl_sim racecar_mcl_tool_cli)

install(TARGETS racecar_mcl_core racecar_mcl_sim racecar_mcl_ros racecar_mcl_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS raycast_bench mcl_bench mcl_replay mcl_calibrate mcl_params global_bench map_scale_bench racing_bench sim_bench sim_to_bag latency_bench
  localizer_node
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY include/racecar_mcl/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY maps launch cfg rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The Python tools (thin entry points of python/racecar_mcl): `rosrun racecar_mcl NAME.py`.
file(GLOB PYTHON_SCRIPTS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/[a-z]*.py)
catkin_install_python(PROGRAMS ${PYTHON_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES scripts/_source_tree.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---------------------------------------------------------------------------------------------
# Tests: one gtest per core module, run by ctest (`make test`).
if(CATKIN_ENABLE_TESTING)
  find_package(GTest REQUIRED)
  set(CORE_TESTS
    pose2
    occupancy_grid
    map_loader
    thread_pool
    project_maps
    raycaster
    tiled_lut
    map_bundle_build
    raycaster_batch
    resampling
    estimation
    scan
    deskew
    motion_model
    slip_motion_model
    beam_model
    beam_calibration
    distance_field
    likelihood_field_model
    particle_filter
    localizer_core
    pose_buffer
    odometry_path
    update_policy
    recovery
    map_bundle
    param_table
  )
  foreach(name ${CORE_TESTS})
    add_executable(${name}_test test/core/${name}_test.cpp)
    target_link_libraries(${name}_test racecar_mcl_core GTest::GTest GTest::Main)
    target_compile_definitions(${name}_test PRIVATE
      MCL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    add_test(NAME core.${name} COMMAND ${name}_test)
  endforeach()
  # --- simulator tests (test/sim/, issue #5) --------------------------------------------------
  set(SIM_TESTS vehicle pure_pursuit odometry_noise lidar_sim simulation pose_error metrics
    lidar_calibration slip sweep speed_profile race_tracks)
  foreach(name ${SIM_TESTS})
    add_executable(sim_${name}_test test/sim/${name}_test.cpp)
    target_link_libraries(sim_${name}_test racecar_mcl_sim GTest::GTest GTest::Main)
    target_compile_definitions(sim_${name}_test PRIVATE
      MCL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    add_test(NAME sim.${name} COMMAND sim_${name}_test)
  endforeach()
  # --- end of simulator tests -----------------------------------------------------------------
  # --- Python tests (test/python/, one per module of python/racecar_mcl) -----------------------
  set(PYTHON_TESTS se2 mapfile bagio timeaxis carmen carmen_faults cmu importers_fuzz mapping
    beesoft overlay report_metrics report_io report_cli testmaps tools_cli accuracy_table
    racing_table)
  foreach(name ${PYTHON_TESTS})
    add_test(NAME scripts.${name}
      COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/python/${name}_test.py)
  endforeach()
  # --- end of Python tests --------------------------------------------------------------------
  add_test(NAME core.ros_free
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/check_core_ros_free.sh ${CMAKE_CURRENT_SOURCE_DIR})
  # --- fuzz harnesses (fuzz/, issue #8) ---------------------------------------------------------
  # Built without libFuzzer (fuzz/replay_main.cpp) to replay the committed seed corpus and check
  # it matches the harnesses' seed encoders; `make fuzz` fuzzes them with clang.
  foreach(name scan grid map_file pose)
    add_executable(fuzz_${name}_replay fuzz/${name}_fuzz.cpp fuzz/replay_main.cpp)
    target_link_libraries(fuzz_${name}_replay racecar_mcl_core)
    target_compile_definitions(fuzz_${name}_replay PRIVATE
      MCL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    add_test(NAME fuzz.corpus_replay.${name} COMMAND fuzz_${name}_replay
      --check-seeds ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${name})
  endforeach()
  # --- end of fuzz harnesses --------------------------------------------------------------------

  # --- ROS tests (test/ros/) -------------------------------------------------------------------
  # rostests of the localizer nodelet in a manager against test_feeder, a node that plays a
  # known trajectory on maps/small.yaml. rostest finds the two executables and the launch files
  # in the install space (`make build` installs). Each rostest starts its own master on a free
  # port; they run serially because they are timing-sensitive on a 2-core machine.
  find_package(rostest REQUIRED)
  add_executable(test_feeder test/ros/feeder.cpp)
  target_include_directories(test_feeder PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_feeder racecar_mcl_ros ${catkin_LIBRARIES})
  add_executable(localizer_rostest test/ros/localizer_rostest.cpp)
  target_include_directories(localizer_rostest PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(localizer_rostest racecar_mcl_core ${catkin_LIBRARIES} GTest::GTest)
  # Parameter files read without a master (as mcl_replay reads them): a plain gtest.
  add_executable(params_test test/ros/params_test.cpp)
  target_link_libraries(params_test racecar_mcl_ros GTest::GTest GTest::Main)
  target_compile_definitions(params_test PRIVATE MCL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_test(NAME ros.params COMMAND params_test)
  add_executable(bag_replay_test test/ros/bag_replay_test.cpp)
  target_link_libraries(bag_replay_test racecar_mcl_ros GTest::GTest GTest::Main)
  target_compile_definitions(bag_replay_test PRIVATE MCL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_test(NAME ros.bag_replay COMMAND bag_replay_test)
  add_executable(scan_input_test test/ros/scan_input_test.cpp)
  target_link_libraries(scan_input_test racecar_mcl_ros GTest::GTest GTest::Main)
  target_compile_definitions(scan_input_test PRIVATE MCL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_test(NAME ros.scan_input COMMAND scan_input_test)
  add_test(NAME scripts.replay
    COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/scripts/replay_test.py
      $<TARGET_FILE:sim_to_bag> $<TARGET_FILE:mcl_replay>)
  add_test(NAME scripts.calibrate
    COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/scripts/calibrate_test.py
      $<TARGET_FILE:sim_to_bag> $<TARGET_FILE:mcl_calibrate>)
  add_test(NAME docs.parameters
    COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/scripts/params_docs_test.py
      $<TARGET_FILE:mcl_params>)
  add_test(NAME tools.cli
    COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/scripts/tools_cli_test.py
      raycast_bench=$<TARGET_FILE:raycast_bench> mcl_bench=$<TARGET_FILE:mcl_bench>
      mcl_replay=$<TARGET_FILE:mcl_replay> global_bench=$<TARGET_FILE:global_bench>
      sim_to_bag=$<TARGET_FILE:sim_to_bag> latency_bench=$<TARGET_FILE:latency_bench>
      sim_bench=$<TARGET_FILE:sim_bench> racing_bench=$<TARGET_FILE:racing_bench>
      mcl_calibrate=$<TARGET_FILE:mcl_calibrate>
      map_scale_bench=$<TARGET_FILE:map_scale_bench>)
  add_executable(global_rostest test/ros/global_rostest.cpp)
  target_include_directories(global_rostest PRIVATE ${catkin_INCLUDE_DIRS}
    ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION})
  target_link_libraries(global_rostest racecar_mcl_sim ${catkin_LIBRARIES} GTest::GTest)
  target_compile_definitions(global_rostest PRIVATE MCL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(global_rostest ${PROJECT_NAME}_generate_messages_cpp)
  add_executable(bad_input_rostest test/ros/bad_input_rostest.cpp)
  target_include_directories(bad_input_rostest PRIVATE ${catkin_INCLUDE_DIRS}
    ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION})
  target_link_libraries(bad_input_rostest racecar_mcl_ros ${catkin_LIBRARIES} GTest::GTest)
  add_dependencies(bad_input_rostest ${PROJECT_NAME}_generate_messages_cpp)
  add_executable(sim_rostest test/ros/sim_rostest.cpp test/ros/sim_switch_rostest.cpp)
  target_include_directories(sim_rostest PRIVATE ${catkin_INCLUDE_DIRS}
    ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION})
  target_link_libraries(sim_rostest racecar_mcl_sim ${catkin_LIBRARIES} GTest::GTest)
  add_dependencies(sim_rostest ${PROJECT_NAME}_generate_messages_cpp)
  add_executable(amcl_params_rostest test/ros/amcl_params_rostest.cpp)
  target_include_directories(amcl_params_rostest PRIVATE ${catkin_INCLUDE_DIRS}
    ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION})
  target_link_libraries(amcl_params_rostest racecar_mcl_ros ${catkin_LIBRARIES} GTest::GTest)
  add_dependencies(amcl_params_rostest ${PROJECT_NAME}_generate_messages_cpp)
  install(TARGETS test_feeder localizer_rostest sim_rostest global_rostest bad_input_rostest
    amcl_params_rostest
    RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  set(ROS_TESTS localizer localizer_map_to_base topics_hz car_launch
    sim_localize_none sim_localize_gaussian sim_localize_drift sim_determinism sim_global
    sim_kidnap sim_switch_models sim_localize_likelihood_field sim_racing amcl_example bad_input)
  install(FILES test/ros/bad_input.yaml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/test/ros)
  # Sanitized code runs 2-10x slower (ThreadSanitizer the most): run_rostest.sh, the launch
  # files' simulation rates and the test nodes scale by MCL_TEST_TIME_SCALE (docs/sanitizers.md).
  set(ROSTEST_TIME_SCALE 1)
  if(MCL_SANITIZE STREQUAL "address")
    set(ROSTEST_TIME_SCALE 3)
  elseif(MCL_SANITIZE STREQUAL "thread")
    set(ROSTEST_TIME_SCALE 6)
  endif()
  foreach(name ${ROS_TESTS})
    # ctest's timeout: the sum of the file's <test time-limit>s (rostest runs them one after the
    # other) plus a minute to start and stop the nodes, scaled like the limits themselves.
    file(READ test/ros/${name}.test rostest_text)
    string(REGEX MATCHALL "time-limit=\"[0-9]+\"" rostest_limits "${rostest_text}")
    set(rostest_timeout 60)
    foreach(limit ${rostest_limits})
      string(REGEX REPLACE "[^0-9]" "" limit "${limit}")
      math(EXPR rostest_timeout "${rostest_timeout} + ${limit}")
    endforeach()
    math(EXPR rostest_timeout "${rostest_timeout} * ${ROSTEST_TIME_SCALE}")
    install(FILES test/ros/${name}.test DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/test/ros)
    add_test(NAME ros.${name}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/run_rostest.sh
        ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/${name}.test ${CMAKE_CURRENT_BINARY_DIR}/rostest)
    set_tests_properties(ros.${name} PROPERTIES RUN_SERIAL TRUE TIMEOUT ${rostest_timeout})
    if(MCL_SANITIZE)
      set_tests_properties(ros.${name} PROPERTIES
        ENVIRONMENT MCL_TEST_TIME_SCALE=${ROSTEST_TIME_SCALE})
    endif()
  endforeach()
  # --- end of ROS tests ------------------------------------------------------------------------
endif()
