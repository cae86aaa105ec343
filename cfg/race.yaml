# racecar_mcl overrides for racing speed (issue #16), loaded over cfg/sim.yaml or cfg/car.yaml:
#   roslaunch racecar_mcl sim.launch race:=true speed:=8 slip:=moderate \
#     localizer_overrides:=$(rospack find racecar_mcl)/cfg/race.yaml
#   racing_bench --params cfg/sim.yaml --overrides cfg/race.yaml
# Every parameter, its default and meaning: docs/parameters.md (`rosrun racecar_mcl mcl_params`).

# --- Motion model ---
# The `slip` model's noise grows with the step's length, turn and the longitudinal and lateral
# acceleration (wheelspin, lock-up, sliding out of a corner), where the odometry model's grows
# with the step alone. Its base spread is the platform's: cfg/sim.yaml keeps the model's
# defaults (the simulator's odometry), cfg/car.yaml sets the MIT RACECAR's (slip_trans, slip_rot,
# slip_rot_per_m). docs/benchmarks.md "Racing speed" has the figures that chose this model.
# mcl_replay: --params cfg/car.yaml --set "{motion_model: slip}".
motion_model: slip
