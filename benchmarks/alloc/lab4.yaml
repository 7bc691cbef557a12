# The lab hall of robots/maps/lab.yaml with a fourth assembly station A4 (and no supply
# pick-ups): the larger allocation instance of benchmarks/allocation.py.
map:
  image: ../../robots/maps/lab.pgm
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
  A4:
    center: [8.0, 12.0]
    size: [1.6, 1.4]
    scan: {center: [8.0, 11.0], size: [1.6, 0.5]}
  F:
    center: [14.0, 17.0]
    size: [1.6, 1.4]
  home:
    center: [14.0, 3.5]
    size: [2.0, 2.0]

# Areas the robots must not enter although the scan shows them free.
virtual_obstacles:
  - [[26.5, 15.0], [29.8, 15.0], [29.8, 19.8], [26.5, 19.8]]   # office corner
  - [[0.2, 6.0], [2.5, 6.0], [2.5, 9.0], [0.2, 9.0]]           # taped-off storage
