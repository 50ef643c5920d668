# nav2 map_server format: drawn by scripts/make_apartment_map.py
image: apartment.pgm
mode: trinary
resolution: 0.05
origin: [-1.0, -1.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
