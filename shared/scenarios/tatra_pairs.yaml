# The 10-random-pairs LPP experiment of section 5.6.1 (Tab. 5.12, Fig. 5.16), on the real Western
# Tatras (SRTM N49E019) instead of Mt. Everest (tile not available). Abstract no-fly zones stand
# for law-enforced NFZs or clouds (5.6.1). Coordinates map-frame metres (x east, y north, z AMSL),
# heading rad clockwise from north.
# Pairs 0-5: the thesis's procedure, shared.scenarios.generate_pairs(world, n=10, d_m=10000,
# seed=512, clearance_m=150), its pairs 1, 2, 4, 6, 7, 9 (the first set of this file).
# Pairs 6-9: the hard case of a 2 deg climb limit (issue 14): the goal 400-900 m above the start
# and behind a ridge higher than itself, shared.scenarios.generate_climb_pairs(world, n=4,
# d_m=10000, dz_m=(400, 900), seed=1): climbs of 12.4-25.7 km at the limit at least. Every pose
# is >= 135 m above terrain + margins within the 100 m horizontal margin, with room to hold (a
# loiter circle of R_min tangent to it is clear).
name: tatra_pairs
description: 10 random start/goal pairs ~10 km apart over the Western Tatras with 4 abstract NFZs, 4 of them climbing 400-900 m to a goal behind a ridge
frame: {lat0_deg: 49.20, lon0_deg: 19.80, alt0_m: 0.0}
box_deg: [49.13, 19.60, 49.30, 19.99]
spacing_m: 90.0
margin_h_m: 100.0
margin_v_m: 100.0
generation:
  pairs_0_5: {procedure: generate_pairs, n: 10, d_m: 10000.0, seed: 512, clearance_m: 150.0, kept: [1, 2, 4, 6, 7, 9]}
  pairs_6_9: {procedure: generate_climb_pairs, n: 4, d_m: 10000.0, dz_m: [400.0, 900.0], seed: 1}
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
  - {start: [-7996, -2176, 2190, -0.049], goal: [-7278, 7778, 1589, 0.448]}   # d = 9998 m, straight line blocked
  - {start: [-10096, 2221, 2099, -1.431], goal: [-79, 3436, 1728, 2.494]}   # d = 10097 m, straight line blocked
  - {start: [8110, -2034, 1674, 2.152], goal: [-417, 3183, 1702, -3.012]}   # d = 9996 m, straight line blocked
  - {start: [10295, -2513, 2073, -1.452], goal: [329, -3349, 2093, 1.850]}   # d = 10002 m, straight line blocked
  - {start: [11366, 3634, 2174, -1.501], goal: [2306, 7750, 1830, 0.054]}   # d = 9957 m, straight line blocked
  - {start: [-3244, 2751, 1966, -1.728], goal: [-12865, 5403, 1177, 2.280]}   # d = 10011 m, straight line blocked
  - {start: [-8932, 9095, 1369, 0.776], goal: [-9940, -855, 1827, 1.738]}   # goal +458 m, ridge 97 m above it
  - {start: [8008, -5248, 1586, -0.784], goal: [-888, -681, 2069, -1.151]}   # goal +482 m, ridge 116 m above it
  - {start: [-12016, -4790, 1027, 1.423], goal: [-2331, -2303, 1923, 2.312]}   # goal +896 m, ridge 270 m above it
  - {start: [-10403, -593, 1654, 1.480], goal: [-650, 1614, 2088, 2.898]}   # goal +434 m, ridge 143 m above it
