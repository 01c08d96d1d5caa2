# AlgorithmsComparisonGPP (Tab. 5.6, 5.5.2): horizontal zigzag pollution profiling in a complex
# scene, 10 cases (start, goal and pollution centre vary), used by bench/gpp.py to compare the
# optimizers (Tabs. 5.10, 5.11). Values the thesis gives are marked with their table; the rest
# is our choice ("choice").
version: 1
id: AlgorithmsComparisonGPP
description: Horizontal zigzag pollution profiling over the Western Tatras (Tab. 5.6 adapted), 10 cases
map:
  # The thesis used a 0.12 x 0.23 deg box around Mt. Everest (N27E086), which we do not have.
  # Choice: the same-sized box over the Western Tatras on the available tile N49E019
  # (ground 916-2200 m), origin at the south-west corner at 0 m AMSL as in Tab. 5.6.
  box: {south_deg: 49.15, west_deg: 19.70, north_deg: 49.27, east_deg: 19.93}
  origin: {lat_deg: 49.15, lon_deg: 19.70, alt_m: 0.0}
  terrain: {source: srtm, spacing_m: 90.0, seed: 4}
  airspace:
    # "the map was filled with artificial obstacles using the airspace map's NFZs" (5.5.1).
    # Choice: three tall prisms the measurement area and the transits must avoid.
    zones:
      - {id: NFZ-A, polygon_m: [[7200, 8200], [8800, 8200], [8800, 9800], [7200, 9800]],
         floor_m: 0.0, ceiling_m: 3000.0}
      - {id: NFZ-B, polygon_m: [[3000, 5500], [5000, 5500], [5000, 7000], [3000, 7000]],
         floor_m: 0.0, ceiling_m: 2600.0}
      - {id: NFZ-C, polygon_m: [[11500, 3500], [13000, 3500], [13000, 6000], [11500, 6000]],
         floor_m: 0.0, ceiling_m: 2800.0}
  # Tab. 5.6: "wind forecast from t0 to t0 + 12 h". Choice: synthetic field, 4 m/s at 1000 m
  # above the lowest ground, seed 2 (up to ~6 m/s at 2400 m: the planning turn radius becomes
  # (22 + 6)^2 / (g tan 6 deg) ~ 750 m, see gcs.gpp.build.planning_envelope).
  wind: {model: synthetic, speed_mps: 4.0, seed: 2, duration_s: 43200}
# The thesis adjusted start, goal and pollution centre "manually"; the first case is also the
# top-level one. Choices that keep every case feasible: no pose flies towards a box edge closer
# than 2 planning turn radii, and no start sits so deep in a valley that the climb to the
# 2400 m polygon cannot get out of it: the Twin Stratos climbs at most 2 deg, so 800 m of climb
# takes 23 km of flight, while it may dive at 15 deg (800 m in 3 km): goals may be low. All
# poses in map-frame metres, headings clockwise from north (choice).
start: {x_m: 1500.0, y_m: 12500.0, alt_amsl_m: 1800.0, heading_deg: 90.0}
goal: {x_m: 15500.0, y_m: 12500.0, alt_amsl_m: 1700.0, heading_deg: 90.0}
# choice: 200 m above the highest ridge; lanes 1500 m apart (~2 x the wind-safe turn radius)
measurement: {radius_m: 2500.0, vertices: 8, alt_amsl_m: 2400.0, lane_spacing_m: 1500.0,
              lane_heading_deg: 90.0}
pollution:
  center: {x_m: 8000.0, y_m: 5000.0, alt_amsl_m: 2400.0}
  rate_per_m: 0.005                          # Tab. 5.6
# kinematics: the Twin Stratos profile (shared/flight/params.py; Tab. 5.3 / 5.5): 22 m/s, roll
# pi/30, climb <= 2 deg, descent <= 15 deg. A `kinematics:` block here would override it.
margins: {horizontal_m: 100.0, vertical_m: 100.0}                # Tab. 5.5
decision: {max_waypoints_start: 3, max_waypoints_goal: 3, alt_min_m: 1200.0, alt_max_m: 3000.0,
           box_margin_m: 100.0}              # choice
criteria:
  weights: {obstacle: 0.2, length: 0.2, wind: 0.2, energy: 0.2, pollution: 0.2}   # 5.5.2
  scaling: {obstacle: 1000.0, length: 0.01, wind: 1.0, energy: 10.0, pollution: 100.0}  # choice, as zywiec
  sample_step_m: 100.0
  # 5.5.2 predates 5.7.1: the energy criterion assumed v_g = v_a and the wind heuristics (4.11)
  # were a separate criterion.
  energy_wind_aware: false
optimizer: {algorithm: pso_pockets, seed: 1}   # the default; bench/gpp.py runs all of them
success: {ft_safety_factor: 2.5}
cases:
  - id: "1"
    start: {x_m: 1500.0, y_m: 12500.0, alt_amsl_m: 1800.0, heading_deg: 90.0}
    goal: {x_m: 15500.0, y_m: 12500.0, alt_amsl_m: 1700.0, heading_deg: 90.0}
    pollution_center: {x_m: 8000.0, y_m: 5000.0, alt_amsl_m: 2400.0}
  - id: "2"
    # start at 2000 m (was 1600 m for the inverted envelope): at 1600 m it lies in a valley whose
    # floor (terrain + margins) reaches 2133 m within 2 km, and no climb at 2 deg got out of it
    # (pso_pockets with 200,000 evaluations, 2 seeds: 7 colliding samples, MIL NCOL 443-445)
    start: {x_m: 1000.0, y_m: 1000.0, alt_amsl_m: 2000.0, heading_deg: 0.0}
    goal: {x_m: 16000.0, y_m: 12500.0, alt_amsl_m: 1800.0, heading_deg: 0.0}
    pollution_center: {x_m: 6000.0, y_m: 8000.0, alt_amsl_m: 2400.0}
  - id: "3"
    # start at 2000 m (was 1600 m): the same reason as case 2 (floor 1939 m within 2 km; 200,000
    # evaluations, 2 seeds: 4 colliding samples, MIL NCOL 298-300)
    start: {x_m: 15500.0, y_m: 1000.0, alt_amsl_m: 2000.0, heading_deg: 270.0}
    goal: {x_m: 1000.0, y_m: 12500.0, alt_amsl_m: 1700.0, heading_deg: 180.0}
    pollution_center: {x_m: 10000.0, y_m: 7000.0, alt_amsl_m: 2400.0}
  - id: "4"
    start: {x_m: 8000.0, y_m: 12500.0, alt_amsl_m: 1500.0, heading_deg: 180.0}
    goal: {x_m: 9000.0, y_m: 12800.0, alt_amsl_m: 1600.0, heading_deg: 0.0}
    pollution_center: {x_m: 9000.0, y_m: 3500.0, alt_amsl_m: 2400.0}
  - id: "5"
    start: {x_m: 1000.0, y_m: 7000.0, alt_amsl_m: 1900.0, heading_deg: 90.0}
    goal: {x_m: 15000.0, y_m: 7000.0, alt_amsl_m: 2200.0, heading_deg: 0.0}
    pollution_center: {x_m: 12000.0, y_m: 9000.0, alt_amsl_m: 2400.0}
  - id: "6"
    start: {x_m: 12000.0, y_m: 12500.0, alt_amsl_m: 1400.0, heading_deg: 225.0}
    goal: {x_m: 2000.0, y_m: 1500.0, alt_amsl_m: 2100.0, heading_deg: 0.0}
    pollution_center: {x_m: 5000.0, y_m: 4000.0, alt_amsl_m: 2400.0}
  - id: "7"
    start: {x_m: 5000.0, y_m: 12800.0, alt_amsl_m: 1400.0, heading_deg: 180.0}
    goal: {x_m: 11000.0, y_m: 12800.0, alt_amsl_m: 1450.0, heading_deg: 0.0}
    pollution_center: {x_m: 13000.0, y_m: 6500.0, alt_amsl_m: 2400.0}
  - id: "8"
    start: {x_m: 15000.0, y_m: 2000.0, alt_amsl_m: 1800.0, heading_deg: 315.0}
    goal: {x_m: 15000.0, y_m: 3500.0, alt_amsl_m: 1900.0, heading_deg: 315.0}
    pollution_center: {x_m: 4000.0, y_m: 9500.0, alt_amsl_m: 2400.0}
  - id: "9"
    start: {x_m: 3000.0, y_m: 11000.0, alt_amsl_m: 1700.0, heading_deg: 45.0}
    goal: {x_m: 14000.0, y_m: 1500.0, alt_amsl_m: 1800.0, heading_deg: 135.0}
    pollution_center: {x_m: 8000.0, y_m: 7000.0, alt_amsl_m: 2400.0}
  - id: "10"
    start: {x_m: 10000.0, y_m: 1000.0, alt_amsl_m: 2000.0, heading_deg: 0.0}
    goal: {x_m: 1000.0, y_m: 4000.0, alt_amsl_m: 1900.0, heading_deg: 90.0}
    pollution_center: {x_m: 9000.0, y_m: 10000.0, alt_amsl_m: 2400.0}
