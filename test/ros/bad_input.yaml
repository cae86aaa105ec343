# bad_input.test's changes to cfg/sim.yaml: odometry from the topic this test relays (so that
# bad odometry messages reach the filter), and diagnostics often enough to watch counters move.
odom_source: topic
diagnostics_period: 0.25
