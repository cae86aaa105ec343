# racecar_mcl parameters for the simulator: a simulated Hokuyo UST-10LX on /scan (1081 beams,
# 270 degrees, 40 Hz, 10 m, frame `laser`) and simulated odometry on /odom at 50 Hz, which also
# publishes tf odom -> base_link. Loaded into the localizer's private namespace by
# launch/localize.launch; names and defaults are in include/racecar_mcl/ros/params.h.
# Not here: map_file (the launch file's `map` argument sets it). The launch file's `particles`
# and `tf_mode` arguments override the values below.

# --- Frames and modes ---
map_frame: map
odom_frame: odom
base_frame: base_link
tf_mode: map_to_odom         # map_to_odom (REP 105) | map_to_base (no odom frame)
publish_tf: true
transform_tolerance: 0.1     # [s] added to the scan stamp of the published map -> odom
# tf: odom -> base_link is read from tf at each scan's stamp. The simulator publishes it, and
# reading it from tf keeps odometry and scan on one clock without a topic subscription.
odom_source: tf              # tf | topic (nav_msgs/Odometry on `odom`)
map_source: file             # file (map_file) | topic (latched OccupancyGrid on `map`)
max_viz_particles: 500       # particles drawn on /pf/viz/particles (0: none)
tf_timeout: 0.05             # [s] how long a scan waits for its transforms
diagnostics_period: 1.0      # [s] between /diagnostics messages

# --- Initial pose (otherwise wait for /initialpose, RViz's "2D Pose Estimate") ---
use_initial_pose: false
global_localization_at_start: false  # without an initial pose, localize globally once the map is in
initial_pose_x: 0.0          # [m] base_link in the map frame
initial_pose_y: 0.0          # [m]
initial_pose_a: 0.0          # [rad] yaw
initial_cov_xx: 0.25         # [m^2] variance of x
initial_cov_yy: 0.25         # [m^2] variance of y
initial_cov_aa: 0.07         # [rad^2] variance of yaw

# --- Particle filter ---
particles: 4000
# KLD sampling (Fox 2003): after each resampling the count the posterior needs, within
# [min_particles, max_particles]; a global initialisation (service, /clicked_point) uses
# max_particles, an initial pose `particles`. max_particles 0: always `particles`.
min_particles: 0              # 0: `particles` (a converged filter keeps at least that many)
max_particles: 100000
kld_err: 0.01                # allowed KL divergence
kld_z: 2.326                 # normal quantile of the bound's confidence (0.99); amcl's kld_z
                             # parameter takes 0.99 itself there, which is not a quantile
resample_threshold: 0.5      # resample when ESS / N falls below this, in (0, 1]
resampling: systematic       # systematic | multinomial
seed: 1                      # same seed, same run (on any number of threads)
threads: 0                   # worker threads; 0 = one per hardware thread

# --- Motion model ---
motion_model: odometry       # odometry (Thrun's rot1-trans-rot2) | gaussian_fixed (MIT filter's)
# Half of car.yaml's: simulated odometry has no wheel slip and no steering-servo error. Raise
# them if the simulator is run with noisier odometry.
alpha1: 0.1                  # [rad^2/rad^2] rotation noise from rotation
alpha2: 0.1                  # [rad^2/m^2] rotation noise from translation
alpha3: 0.1                  # [m^2/m^2] translation noise from translation
alpha4: 0.1                  # [m^2/rad^2] translation noise from rotation
sigma_x: 0.05                # [m] per update, gaussian_fixed (and noise_when_stationary)
sigma_y: 0.025               # [m] per update, gaussian_fixed
sigma_theta: 0.25            # [rad] per update, gaussian_fixed
noise_when_stationary: false # a parked car keeps its particle cloud

# --- Beam sensor model ---
# Mixture weights: each >= 0, z_rand > 0, and z_hit + z_short + z_max + z_rand must be 1.
z_hit: 0.75
z_short: 0.01
z_max: 0.07
z_rand: 0.17
sigma_hit: 0.1               # [m] the simulated lidar is more precise than the real one
short_model: linear          # linear | exponential
lambda_short: 0.5            # [1/m] exponential short model only
max_range: 10.0              # [m] also the raycasting range; longer readings are max-range
table_size: 200              # bins of the p(z | d) table over [0, max_range]
squash: 2.2                  # log-weight divided by this (neighbouring beams are not independent)
max_beams: 61                # beams kept per scan, evenly spaced among the usable ones

# --- Raycasting ---
raycaster: lut               # lut | pcddt | cddt | ray_marching | bresenham
theta_bins: 108              # heading bins of cddt, pcddt, lut (3.33 degrees each)
unknown_is_occupied: true    # unknown map cells stop rays
lut_max_memory_mb: 1024.0    # [MiB] lut larger than this falls back to pcddt

# --- Robustness ---
max_odom_jump: 1.0           # [m] a longer odometry step between scans is an odometry reset
max_odom_jump_angle: 1.0     # [rad] likewise for a turn
max_initial_pose_distance: 1000.0  # [m] initial poses farther from the map are refused
update_min_d: 0.01           # [m] correct only after moving this far since the last correction
update_min_a: 0.01           # [rad] ... or turning this much (a parked car keeps its cloud)

# --- Recovery (augmented MCL: lost when the short-term average of the per-beam scan
# log-likelihood falls this far below the long-term one; then particles are injected) ---
recovery: true
recovery_alpha_slow: 0.001   # long-term average's rate per correction, in (0, 1)
recovery_alpha_fast: 0.1     # short-term average's rate, in (alpha_slow, 1]
recovery_lost_drop: 1.0      # [nats per beam] lost below long-term minus this
recovery_lost_after: 10      # corrections the drop must last (0.25 s at 40 Hz)
recovery_inject_fraction: 0.1  # share of the particles replaced per correction while lost
recovery_candidates: 50      # free-space candidates scored per injected particle
