# AdaptiveLPP2 (Tab. 5.20): re-plan every 900 s to the same goal. Adapted placement (SPEC.md):
# origin 49.15 N, 19.60 E; thesis poses with z lowered by 3400 m; the straight line is blocked.
name: adaptive_lpp2
description: Cyclic re-planning to the same goal every 900 s
frame: {lat0_deg: 49.15, lon0_deg: 19.60, alt0_m: 0.0}
box_deg: [49.13, 19.58, 49.23, 19.96]
spacing_m: 90.0
margin_h_m: 100.0
margin_v_m: 100.0
max_connection_distance_m: 5000.0
criteria: {ft_max_s: 5185.0, ncol: 0, ct_max_s: 4.55}
nfz: []
pairs:
  - {start: [3850.0, 4800.0, 1900.0, pi/4], goal: [22750.0, 6850.0, 2100.0, -3*pi/4]}
events:
  - {t_s: 900.0, kind: replan, period_s: 900.0}
