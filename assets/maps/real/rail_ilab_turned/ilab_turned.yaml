# rail_ilab's image, unchanged, placed with an origin yaw: the lab as a map frame turned
# by 0.5 rad sees it (derived here, not from the source repository; see ../SOURCES.md).
image: ../rail_ilab/ilab.pgm
resolution: 0.050000
origin: [2.0, -1.0, 0.5]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
