# APPBlackCarbonKongsvegen (Tab. 5.27, simplified static case of 5.7.3): black carbon over the
# Kongsvegen glacier, a long HALE mission in strong wind. Values the thesis gives are marked;
# every other value is our choice ("choice").
version: 1
id: APPBlackCarbonKongsvegen
description: Black carbon over Kongsvegen (Tab. 5.27), static case, synthetic terrain, strong wind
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
# Choice (the thesis gives no polygon; its paths are ~265 km): 8 vertices on a 6000 m circle,
# lanes 2500 m apart (2 x the wind-safe turn radius of ~1.2 km in 14 m/s), at 5000 m AMSL.
measurement: {radius_m: 6000.0, vertices: 8, alt_amsl_m: 5000.0, lane_spacing_m: 2500.0,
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
optimizer: {algorithm: pso_pockets, seed: 1}   # Tab. 5.27: ACO_R; bench/gpp.py ranks pso_pockets first
success:
  ft_safety_factor: 2.5        # 5.7.3, simplified case
