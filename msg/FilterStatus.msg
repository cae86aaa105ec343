# One localizer update, published on ~status after every processed scan.
Header header          # stamp: the scan's; frame_id: the map frame
string result          # updated | stationary (no motion, estimate republished) | correction_rejected
float64 ess            # effective sample size after the update, in [1, particles]
uint32 particles       # number of particles
float64 update_ms      # [ms] wall time of the filter update (motion, sensor model, resampling)
uint64 updates         # sensor corrections applied since the start
