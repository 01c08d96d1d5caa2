# AdaptiveLPP3 (Tab. 5.22): after 150 s a new obstacle (e.g. a storm cloud) appears that obscures
# the goal. Our choice: the prism stands between the aircraft (after 150 s) and the goal and
# covers the goal's direct approach, but not the goal itself (the thesis's UAV still reaches it;
# a zone containing the goal would make the goal INVALID_GOAL). Origin 49.15 N, 19.80 E (SPEC.md).
name: adaptive_lpp3
description: A new no-fly zone obscuring the goal appears after 150 s
frame: {lat0_deg: 49.15, lon0_deg: 19.80, alt0_m: 0.0}
box_deg: [49.13, 19.78, 49.22, 19.99]
spacing_m: 90.0
margin_h_m: 100.0
margin_v_m: 100.0
max_connection_distance_m: 5000.0
criteria: {ft_max_s: 1535.0, ncol: 0, ct_max_s: 4.55}
nfz: []
pairs:
  - {start: [12000.0, 2500.0, 2100.0, pi], goal: [770.0, 3300.0, 1900.0, pi/4]}
events:
  - t_s: 150.0
    kind: nfz_appears
    nfz: {id: storm-cell, name: "emerging obstacle (storm cell)", floor_m: 0.0, ceiling_m: 4000.0,
          polygon_m: [[1700, 1800], [3700, 1800], [3700, 4800], [1700, 4800]]}
