# AdaptiveLPP1's legs as the daemon asks for them on the right-way-round envelope (climb <= 2 deg,
# dive <= 15 deg): the LPP requests of the end-to-end run (tests/sil/test_lpp_scenarios.py, seed 1,
# 2026-12-19), same map as adaptive_lpp1 (real SRTM terrain, no NFZ), plus lead-in poses further
# along the lead-in. The hard parts are climbs now:
#   pairs 0-3: the first leg from the lead-in (heading south at 2100 m) to goal 1 (770, 3300,
#     1900, pi) in the valley behind the ridge whose floor (terrain + margin) reaches ~2170 m:
#     climb 100+ m over the ridge at 2 deg, then dive into the valley;
#   pair 4: the goal change 300 s in (heading away from goal 2, 500 m lower: a dive, no longer
#     the 12.2 km detour a -2 deg limit needed);
#   pair 5: the return home after the mission from goal 2 (1600 m, a valley) to home = goal 1
#     (1900 m) behind the ridge: a climb of 300 m plus the ridge, from a valley start; the
#     previous planner returned TIMEOUT here (only the straight route fitted in 0.64 s).
# Poses: map metres (x east, y north, z AMSL), heading rad clockwise from north; the comment is the
# daemon's LAT,LON,ALT_AMSL,HDG_DEG.
name: adaptive_lpp1_leg
description: AdaptiveLPP1's legs (ridge climb, dive after the goal change, return home behind the ridge), daemon requests
frame: {lat0_deg: 49.15, lon0_deg: 19.80, alt0_m: 0.0}
box_deg: [49.13, 19.78, 49.22, 19.99]
spacing_m: 90.0
margin_h_m: 100.0
margin_v_m: 100.0
budget_s: 0.95
nfz: []
pairs:
  - {start: [12000.0, 2056.5, 2100.0, 3.1437], goal: [770.0, 3300.0, 1900.0, pi]}     # 49.1683683,19.9644991,2100.0,180.12
  - {start: [12000.0, 1500.0, 2100.0, pi], goal: [770.0, 3300.0, 1900.0, pi]}         # the lead-in 1 km on
  - {start: [12000.0, 1000.0, 2100.0, pi], goal: [770.0, 3300.0, 1900.0, pi]}         # the lead-in 1.5 km on
  - {start: [12000.0, 2300.0, 2100.0, pi], goal: [770.0, 3300.0, 1900.0, pi]}         # the lead-in 200 m on
  - {start: [5819.2, 2799.9, 2112.3, 4.9249], goal: [8700.0, 5700.0, 1600.0, pi/4]}   # 49.1751399,19.8797814,2112.3,282.18
  - {start: [9266.4, 5957.6, 1600.0, 1.2116], goal: [770.0, 3300.0, 1900.0, pi]}      # 49.2034855,19.9271266,1600.0,69.42
