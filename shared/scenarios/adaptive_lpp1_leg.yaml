# AdaptiveLPP1's first leg as the daemon asks for it (issue 8, 30-seed end-to-end benchmark,
# 2026-12-13): the 14 lead-in poses from which the onboard LPP was asked for a path to goal 1,
# same map as adaptive_lpp1 (real SRTM terrain, no NFZ). The goal (770, 3300, 1900, pi) sits in
# a valley 1.4 km behind a ridge whose floor (terrain + margin) reaches ~2170 m, so a path over
# the ridge must lose ~270 m more than the -2 deg descent limit allows in a straight line
# (helices near the goal), and the ways around the ridge are narrow. Before onboard.lpp.goal_lift
# the default planner returned TIMEOUT in ~1/3 (end to end) to ~4/5 (in-process, loaded
# machine) of the 0.95 s queries. Poses: map metres (x east, y north, z AMSL), heading rad
# clockwise from north; the comment is the daemon's LAT,LON,ALT_AMSL,HDG_DEG.
name: adaptive_lpp1_leg
description: AdaptiveLPP1 first leg (ridge, then a goal lower than a -2 deg glide reaches), 14 lead-in poses
frame: {lat0_deg: 49.15, lon0_deg: 19.80, alt0_m: 0.0}
box_deg: [49.13, 19.78, 49.22, 19.99]
spacing_m: 90.0
margin_h_m: 100.0
margin_v_m: 100.0
budget_s: 0.95
nfz: []
pairs:
  - {start: [11813.9, 1863.4, 2100.0, 4.2836], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1666364,19.9619420,2100.0,245.43
  - {start: [11751.1, 1887.7, 2100.0, 4.3879], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1668557,19.9610816,2100.0,251.41
  - {start: [12206.4, 1903.7, 2100.0, 3.7155], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1669904,19.9673241,2100.0,212.88
  - {start: [11651.3, 1939.5, 2100.0, 4.5612], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1673233,19.9597153,2100.0,261.34
  - {start: [12228.7, 2009.1, 2100.0, 3.8135], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1679381,19.9676333,2100.0,218.50
  - {start: [11544.6, 2022.1, 2100.0, 4.7656], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1680679,19.9582555,2100.0,273.05
  - {start: [12403.6, 2102.6, 2100.0, 3.6137], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1687745,19.9700334,2100.0,207.05
  - {start: [11467.5, 2110.1, 2100.0, 4.9438], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1688607,19.9572005,2100.0,283.26
  - {start: [11337.3, 2513.6, 2100.0, 5.5920], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1724900,19.9554282,2100.0,320.40
  - {start: [12809.8, 2810.1, 2100.0, 2.2270], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1751255,19.9756235,2100.0,127.60
  - {start: [11426.7, 2828.9, 2100.0, 6.0949], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1753218,19.9566628,2100.0,349.21
  - {start: [11474.5, 2898.1, 2100.0, 6.2249], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1759436,19.9573191,2100.0,356.66
  - {start: [11582.0, 3009.6, 2100.0, 0.1768], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1769432,19.9587959,2100.0,10.13
  - {start: [11801.1, 3129.8, 2100.0, 0.5547], goal: [770.0, 3300.0, 1900.0, pi]}   # 49.1780200,19.9618035,2100.0,31.78
