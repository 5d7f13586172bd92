image: warehouse_speed.pgm
mode: scale
resolution: 0.03
origin: [-15.1, -25, 0]
negate: 0
occupied_thresh: 1.0
free_thresh: 0.0
