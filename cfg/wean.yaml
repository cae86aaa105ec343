# racecar_mcl parameters for the CMU Wean Hall log (CMU 16-831 robotdata1.log, a SICK with 180
# beams over 180 degrees, wean.dat at 10 cm) with mcl_replay --global, after
# scripts/cmu_to_bag.py --range-bias 0.17 and scripts/cmu_map.py (see scripts/accuracy_bench.sh).
# cfg/intel.yaml with, from the measurements in docs/benchmarks.md (Wean):
#   sigma_hit 0.2, squash 8, 60 beams: the map's walls sit ~0.17 m closer than the scans see
#     them and its corridors are crowded; 0.1 with 180 beams is too sharp for a 10 cm map.
#   recovery off: its scan-matched injection (and the 10 s of 5 % injection after a global
#     start) keep pulling the estimate to places that explain one scan well, 20-40 m away.

# --- Frames and modes ---
map_frame: map
odom_frame: odom
base_frame: base_link
tf_mode: map_to_odom         # map_to_odom (REP 105) | map_to_base (no odom frame)
publish_tf: true
transform_tolerance: 0.1     # [s] added to the scan stamp of the published map -> odom
odom_source: topic            # the importers write nav_msgs/Odometry on /odom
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
particles: 50000             # the global start's cloud (accuracy_bench.sh's earlier --set)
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
# 0.1 each. Swept at 61 beams and squash 2.2: RMSE 0.073 m at 0.05, 0.075 m at 0.1, 0.087 m at
# 0.2; the log's heading drift is corrected at every scan.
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
sigma_hit: 0.2               # [m] the 10 cm map's walls are ~0.17 m off (see the header)
short_model: linear          # linear | exponential
lambda_short: 0.5            # [1/m] exponential short model only
max_range: 30.0             # [m] the Intel lab is about 30 m across; the SICK reads up to 81 m
table_size: 200              # bins of the p(z | d) table over [0, max_range]
squash: 8.0                  # log-weight divided by this (60 beams, 10 cm map)
max_beams: 60                # every third beam

# --- Raycasting ---
raycaster: lut               # lut | pcddt | cddt | ray_marching | bresenham
theta_bins: 216              # heading bins of cddt, pcddt, lut (1.67 degrees: ranges are long)
unknown_is_occupied: true    # unknown map cells stop rays
lut_max_memory_mb: 1024.0    # [MiB] lut larger than this falls back to pcddt

# --- Robustness ---
max_odom_jump: 5.0            # [m] scans are 0.5 m (up to 2 m) apart in this log
max_odom_jump_angle: 3.0      # [rad] and the robot turns up to 1.5 rad between two
max_initial_pose_distance: 1000.0  # [m] initial poses farther from the map are refused
update_min_d: 0.01           # [m] correct only after moving this far since the last correction
update_min_a: 0.01           # [rad] ... or turning this much (a parked car keeps its cloud)

# --- Recovery (augmented MCL: lost when the short-term average of the per-beam scan
# log-likelihood falls this far below the long-term one; then particles are injected) ---
recovery: false              # see the header; the global start's candidate draw still runs
recovery_alpha_slow: 0.001   # long-term average's rate per correction, in (0, 1)
recovery_alpha_fast: 0.1     # short-term average's rate, in (alpha_slow, 1]
recovery_lost_drop: 2.0      # [nats per beam] lost below long-term minus this (1.0 gave one false lost event on this log)
recovery_lost_after: 10      # corrections the drop must last (0.25 s at 40 Hz)
recovery_inject_fraction: 0.1  # share of the particles replaced per correction while lost
recovery_candidates: 50      # free-space candidates scored per injected particle
