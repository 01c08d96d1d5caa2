# The 10-random-pairs LPP experiment of section 5.6.1 (Tab. 5.12, Fig. 5.16), on the real Western
# Tatras (SRTM N49E019) instead of Mt. Everest (tile not available). Abstract no-fly zones stand
# for law-enforced NFZs or clouds (5.6.1). Pairs: shared.scenarios.generate_pairs(world,
# n=10, d_m=10000, seed=512, clearance_m=150) on this map; coordinates map-frame metres (x east,
# y north, z AMSL), heading rad clockwise from north.
name: tatra_pairs
description: 10 random start/goal pairs ~10 km apart over the Western Tatras with 4 abstract NFZs
frame: {lat0_deg: 49.20, lon0_deg: 19.80, alt0_m: 0.0}
box_deg: [49.13, 19.60, 49.30, 19.99]
spacing_m: 90.0
margin_h_m: 100.0
margin_v_m: 100.0
generation: {n: 10, d_m: 10000.0, seed: 512, clearance_m: 150.0}
nfz:
  - {id: nfz-a, name: "abstract A (full height)", floor_m: 0.0, ceiling_m: 4000.0,
     polygon_m: [[-7000, 1000], [-5000, 1000], [-5000, 3000], [-7000, 3000]]}
  - {id: nfz-b, name: "abstract B (cloud 1500-2600 m)", floor_m: 1500.0, ceiling_m: 2600.0,
     polygon_m: [[2000, -2500], [3500, -2500], [3500, 500], [2000, 500]]}
  - {id: nfz-c, name: "abstract C (hexagon)", floor_m: 0.0, ceiling_m: 4000.0,
     polygon_m: [[9500, 4000], [8750, 5300], [7250, 5300], [6500, 4000], [7250, 2700], [8750, 2700]]}
  - {id: nfz-d, name: "abstract D (full height)", floor_m: 0.0, ceiling_m: 4000.0,
     polygon_m: [[-3000, -5750], [-1000, -5750], [-1000, -4250], [-3000, -4250]]}
pairs:
  - {start: [-8512, 8817, 1179, -1.680], goal: [-9279, -1101, 2181, -1.144]}   # d = 9998 m, straight line blocked
  - {start: [-7996, -2176, 2190, -0.049], goal: [-7278, 7778, 1589, 0.448]}   # d = 9998 m, straight line blocked
  - {start: [-10096, 2221, 2099, -1.431], goal: [-79, 3436, 1728, 2.494]}   # d = 10097 m, straight line blocked
  - {start: [-1489, 8655, 2097, 0.907], goal: [916, -1057, 2185, -0.751]}   # d = 10006 m, straight line clear
  - {start: [8110, -2034, 1674, 2.152], goal: [-417, 3183, 1702, -3.012]}   # d = 9996 m, straight line blocked
  - {start: [-1485, 6951, 1571, -1.085], goal: [1618, -2529, 2174, 0.263]}   # d = 9994 m, straight line blocked
  - {start: [10295, -2513, 2073, -1.452], goal: [329, -3349, 2093, 1.850]}   # d = 10002 m, straight line blocked
  - {start: [11366, 3634, 2174, -1.501], goal: [2306, 7750, 1830, 0.054]}   # d = 9957 m, straight line blocked
  - {start: [2155, 7072, 1817, 1.833], goal: [993, -2869, 2010, 3.141]}   # d = 10011 m, straight line blocked
  - {start: [-3244, 2751, 1966, -1.728], goal: [-12865, 5403, 1177, 2.280]}   # d = 10011 m, straight line blocked
