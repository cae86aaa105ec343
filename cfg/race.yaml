# racecar_mcl overrides for racing speed (issue #16), loaded over cfg/sim.yaml or cfg/car.yaml:
#   roslaunch racecar_mcl sim.launch race:=true speed:=8 slip:=moderate \
#     localizer_overrides:=$(rospack find racecar_mcl)/cfg/race.yaml
#   racing_bench --params cfg/sim.yaml --overrides cfg/race.yaml
# Every parameter, its default and meaning: docs/parameters.md (`rosrun racecar_mcl mcl_params`).

# --- Motion model ---
# The `slip` model's noise grows with the step's length, turn and the longitudinal and lateral
# acceleration (wheelspin, lock-up, sliding out of a corner), where the odometry model's grows
# with the step alone. Its defaults (slip_trans, slip_lat, slip_rot, ...) are used as they are:
# docs/benchmarks.md "Racing speed" has the figures that chose this model.
motion_model: slip
