# racecar_mcl parameters for campus-size maps (issue #17: build/maps/campus.yaml from `make
# campus`, 300 x 300 m at 5 cm, 36 M cells), with the node's defaults otherwise. Only what
# differs from the defaults is here: every parameter, its default and meaning are in
# docs/parameters.md (`rosrun racecar_mcl mcl_params`). docs/benchmarks.md ("Campus-size maps")
# has the figures.

# --- Recovery ---
# A global start scores 10 candidates per particle; on a map this large no lut table exists for
# most of them and each ray is marched (0.2-0.3 us). The best tenth by a coarse distance field
# of their beam end points is scored by the sensor model: the cloud is drawn in about 4 s
# instead of 15 s with 100,000 particles.
global_prefilter: 0.1
