# racecar_mcl parameters for the real car (MIT RACECAR): a Hokuyo UST-10LX on urg_node
# publishing /scan in frame `laser` (1081 beams, 270 degrees, 40 Hz), and VESC odometry on
# /vesc/odom from vesc_to_odom. Loaded into the localizer's private namespace by
# launch/localize.launch (launch/car.launch passes this file). Only what differs from the
# defaults is here: every parameter, its default and meaning are in docs/parameters.md.
# Not here: map_file (the launch file's `map` argument sets it). The launch file's `particles`
# and `tf_mode` arguments override the values below.

# --- Frames and modes ---
# topic: the odometry message, not tf. vesc_to_odom stamps each message with the VESC state it
# integrated but its tf with the time it publishes, and the racecar stack runs it with
# publish_tf false by default; the message works either way. (RViz and tf users still need
# odom -> base_link on tf: car.launch starts vesc_to_odom with publish_tf true.)
odom_source: topic           # tf | topic (nav_msgs/Odometry on `odom`)

# --- Particle filter ---
max_particles: 100000

# --- Beam sensor model ---
# Learnt by mcl_calibrate (EM, docs/calibration.md) from localization_bag3.bag (MIT RACECAR,
# Stata basement; 218 scans, 13,298 beams at these settings: 61 beams, 10 m, lut, 200 bins)
# with the poses of a tracking pass of this file with the defaults; mean log-likelihood
# -3.305 -> -3.102 nats per beam. Replays of the bag, seeds 1-3: scan agreement 0.816 / 0.816 /
# 0.814 with the defaults (z_hit 0.75, z_short 0.01, z_max 0.07, z_rand 0.17, sigma_hit 0.2),
# 0.820 / 0.818 / 0.817 with these; global localization converges with either. Fit again after
# changing max_beams, max_range, table_size or the raycaster.
z_hit: 0.798986
z_short: 0.067346
z_max: 0.011260
z_rand: 0.122408
sigma_hit: 0.098849          # [m]

# --- Motion model ---
# The odometry model at its defaults (alpha1-4 0.2). For the `slip` model (cfg/race.yaml over
# this file) its spread per step as the odometry model's: sqrt(0.2) = 0.45 along the step per
# metre, on the heading per radian of turn and per metre. With the slip model's own defaults
# (made for the simulator's cleaner odometry) the MIT RACECAR bag's replay (seed 1, deskew on)
# loses the scan (agreement 0.69 instead of the odometry model's 0.815); with these, 0.815.
slip_trans: 0.45             # [m/m]
slip_rot: 0.45               # [rad/rad]
slip_rot_per_m: 0.45         # [rad/m]
