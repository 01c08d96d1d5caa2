# APPBlackCarbonKongsvegen at the thesis's scale (Tab. 5.27, simplified static case of 5.7.3):
# the same mission as kongsvegen.yaml (box, origin, terrain, wind, start, goal, pollution, margins)
# with a measurement area sized to the thesis's figures instead of our small 6 km polygon.
# Tab. 5.27 publishes no polygon, only its FT limit: 21125 s = eq. (5.11) at s_m 2.5 over the
# thesis's waypoints, i.e. 185.9 km of weighted legs (horizontal + 28.7 m per metre climbed +
# 3.9 m per metre descended). Choice: the largest disc that fits the box's 9.1 km south of the
# pollution centre with its turns (7.5 km), and the lane spacing that makes eq. (5.11) over the
# plan's waypoints about 21125 s (1250 m: 12 lanes; 21.2 ks for a GPP plan, 22.6 ks over the
# expert's lane ends). Plans are then ~250-300 km long (Tab. 5.28: 246-302 km, reference 239 km).
# The 500 m climb to the goal (5000 -> 5500 m) at <= 2 deg needs 14.3 km: the GPP flies it as a
# helix near the goal (Dubins airplane, shared/flight/params.TWIN_STRATOS). kongsvegen.yaml stays
# the small mission the other figures use.
version: 1
id: APPBlackCarbonKongsvegen
description: Black carbon over Kongsvegen (Tab. 5.27) at the thesis's scale (~260 km), static case, synthetic terrain, strong wind
map:
  # Tab. 5.27: box 78.75-78.94 N, 11.80-13.20 E, origin at Ny-Alesund airport 78.927778 N
  # 11.874722 E, 0 m. SRTM does not cover Svalbard (> 60 N): the terrain is the project's
  # deterministic synthetic terrain (choice: seed 7, 200 m grid, ground ~300-2000 m).
  box: {south_deg: 78.75, west_deg: 11.80, north_deg: 78.94, east_deg: 13.20}
  origin: {lat_deg: 78.927778, lon_deg: 11.874722, alt_m: 0.0}
  terrain: {source: synthetic, spacing_m: 200.0, seed: 7}
  # "stronger wind than in the previous case" (5.7.3). Choice: 10 m/s at 1000 m above the lowest
  # ground (about 13-15 m/s at 5 km), 12 h forecast.
  wind: {model: synthetic, speed_mps: 10.0, seed: 11, duration_s: 43200}
# Tab. 5.27 gives start (3850, 4800, 5300, pi/4) and goal (22750, 6850, 5500, -3/4 pi), but
# y = 4800 / 6850 m lie north of the thesis's own box (which ends 1.2 km north of the origin).
# Choice: mirror y into the box (the glacier lies south-east of the airport).
start: {x_m: 3850.0, y_m: -4800.0, alt_amsl_m: 5300.0, heading_deg: 45.0}
goal: {x_m: 22750.0, y_m: -6850.0, alt_amsl_m: 5500.0, heading_deg: 225.0}
# Choice (see the head of this file): 8 vertices on a 7500 m circle, lanes 1250 m apart, at the
# pollution centre's 5000 m AMSL. The lanes are closer than 2 x the wind-safe turn radius
# (1523 m), so the GPP joins them with wider Dubins turns outside the polygon.
measurement: {radius_m: 7500.0, vertices: 8, alt_amsl_m: 5000.0, lane_spacing_m: 1250.0,
              lane_heading_deg: 90.0}
pollution:
  center: {lat_deg: 78.8342, lon_deg: 12.6826, alt_amsl_m: 5000.0}      # Tab. 5.27
  rate_per_m: 0.005                                                    # Tab. 5.27
# kinematics: the Twin Stratos profile (shared/flight/params.py; Tab. 5.3 / 5.5): 22 m/s, roll
# pi/30, climb <= 2 deg, descent <= 15 deg. A `kinematics:` block here would override it.
margins: {horizontal_m: 500.0, vertical_m: 100.0}                      # Tab. 5.27
decision: {max_waypoints_start: 3, max_waypoints_goal: 3, alt_min_m: 2500.0, alt_max_m: 6000.0,
           box_margin_m: 500.0}        # choice
criteria:
  weights: {obstacle: 0.25, length: 0.25, wind: 0.0, energy: 0.25, pollution: 0.25}  # 5.7.1, choice
  scaling: {obstacle: 1000.0, length: 0.01, wind: 1.0, energy: 10.0, pollution: 100.0}  # choice
  sample_step_m: 200.0         # choice: 500 m horizontal margin, a long path
  energy_wind_aware: true      # 5.7.1
# Local waypoints every 300 m (5.6.4: 100 m): a ~260 km plan at 100 m is ~2600 mission items, more
# than the autopilot's mission store holds (the SIL's 1000, shared/sil/config.py; PX4 on a flight
# controller 2000); at 300 m it is ~880.
optimizer: {algorithm: pso_pockets, seed: 1, local_path_step_m: 300.0}   # Tab. 5.27: ACO_R
success:
  ft_safety_factor: 2.5        # 5.7.3, simplified case
