image: hall.pgm
mode: trinary
resolution: 0.1
origin: [-12.3, -7.6, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
