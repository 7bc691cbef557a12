# expect: 4:1: regions: expected a mapping of region names to {center, size}
# A factory hall shaped like the Bosch robotics lab of the paper (Fig. 11), 30 m x 20 m.
# A divider with a 3 m door splits the hall; A3 lies behind it, far from A1 and A2.
map:
  image: lab.pgm
  resolution: 0.1
  origin: [0.0, 0.0, 0.0]
  occupied_thresh: 0.65
  free_thresh: 0.196
  negate: 0

