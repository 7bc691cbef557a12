# expect: 32:13: regions.F.center: lies on a blocked cell or outside the map
# A factory hall shaped like the Bosch robotics lab of the paper (Fig. 11), 30 m x 20 m.
# A divider with a 3 m door splits the hall; A3 lies behind it, far from A1 and A2.
map:
  image: lab.pgm
  resolution: 0.1
  origin: [0.0, 0.0, 0.0]
  occupied_thresh: 0.65
  free_thresh: 0.196
  negate: 0

regions:
  A1:
    center: [2.5, 3.0]
    size: [1.6, 1.4]
    scan: {center: [2.5, 2.0], size: [1.6, 0.5]}
    worker: [2.5, 0.6]
    indicators: {s1: [1.3, 1.3, 1.0], s2: [3.7, 1.3, 1.0]}
  A2:
    center: [8.5, 3.0]
    size: [1.6, 1.4]
    scan: {center: [8.5, 2.0], size: [1.6, 0.5]}
    worker: [8.5, 0.6]
    indicators: {s1: [7.3, 1.3, 1.0], s2: [9.7, 1.3, 1.0]}
  A3:
    center: [26.0, 3.0]
    size: [1.6, 1.4]
    scan: {center: [26.0, 2.0], size: [1.6, 0.5]}
    worker: [26.0, 0.6]
    indicators: {s1: [24.8, 1.3, 1.0], s2: [27.2, 1.3, 1.0]}
  F:
    center: [140.0, 17.0]
    size: [1.6, 1.4]
  S1:
    center: [2.0, 13.0]
    size: [1.4, 1.6]
  S2:
    center: [2.0, 17.5]
    size: [1.4, 1.6]
  home:
    center: [14.0, 3.5]
    size: [2.0, 2.0]

# Areas the robots must not enter although the scan shows them free.
virtual_obstacles:
  - [[26.5, 15.0], [29.8, 15.0], [29.8, 19.8], [26.5, 19.8]]   # office corner
  - [[0.2, 6.0], [2.5, 6.0], [2.5, 9.0], [0.2, 9.0]]           # taped-off storage
