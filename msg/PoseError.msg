# Localization error: the localizer's estimate minus the ground truth at the estimate's stamp,
# published by the racecar_mcl evaluator at scan rate.
Header header          # stamp: the scan's; frame_id: the map frame the errors are expressed in
float64 x              # [m] estimate.x - truth.x
float64 y              # [m] estimate.y - truth.y
float64 theta          # [rad] estimate.theta - truth.theta, wrapped to (-pi, pi]
float64 distance       # [m] hypot(x, y)
float64 along_track    # [m] position error along the true heading (positive: estimate ahead)
float64 cross_track    # [m] position error to the left of the true heading
