# AdaptiveLPP1 (Tab. 5.18): the goal changes after 300 s of flight. Placement adapted to the
# available tile (SPEC.md): origin 49.15 N, 19.80 E, 0 m; the straight start-goal line cuts about
# 300 m into terrain + margin. Headings from Tab. 5.18 (rad clockwise from north).
name: adaptive_lpp1
description: Goal changes during flight (after 300 s)
frame: {lat0_deg: 49.15, lon0_deg: 19.80, alt0_m: 0.0}
box_deg: [49.13, 19.78, 49.22, 19.99]
spacing_m: 90.0
margin_h_m: 100.0
margin_v_m: 100.0
max_connection_distance_m: 10000.0
criteria: {ft_max_s: 1024.0, ncol: 0, ct_max_s: 4.55}
nfz: []
pairs:
  - {start: [12000.0, 2500.0, 2100.0, pi], goal: [770.0, 3300.0, 1900.0, pi]}
events:
  - {t_s: 300.0, kind: goal_change, goal: [8700.0, 5700.0, 1600.0, pi/4]}
