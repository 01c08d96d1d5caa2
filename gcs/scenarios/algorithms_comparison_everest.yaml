# AlgorithmsComparisonGPP (Tab. 5.6, 5.5.2) on the thesis's own map box, with a SYNTHETIC TERRAIN
# shaped like Mt. Everest and its surroundings (shared/maps/synthetic_everest.py: the massif's
# summits and ridges at their published positions and heights, not real ground). The optimizer
# comparison of bench/thesis.py (Tabs. 5.10 / 5.11) runs it next to our Tatra cases
# (algorithms_comparison.yaml). Values the thesis gives are marked with their table; the rest is
# our choice ("choice").
version: 1
id: AlgorithmsComparisonGPPEverest
description: Horizontal zigzag pollution profiling on Tab. 5.6's Everest box, SYNTHETIC TERRAIN, 10 cases
map:
  # Tab. 5.6: rectangle (27.93 N, 86.79 E) - (28.05 N, 87.02 E), local origin at its south-west
  # corner, 0 m AMSL. The SRTM tile N27E086 the thesis used is not available: the terrain is the
  # synthetic Everest massif (ground 5083-8816 m on this 90 m grid, Everest's summit 8848 m).
  box: {south_deg: 27.93, west_deg: 86.79, north_deg: 28.05, east_deg: 87.02}
  origin: {lat_deg: 27.93, lon_deg: 86.79, alt_m: 0.0}
  terrain: {source: synthetic_everest, spacing_m: 90.0}
  airspace:
    # "the map was filled with artificial obstacles using the airspace map's NFZs" (5.5.1).
    # Choice: the three prisms of our Tatra cases, at the same map positions, raised by the
    # 5000 m between the two terrains' valley floors.
    zones:
      - {id: NFZ-A, polygon_m: [[7200, 8200], [8800, 8200], [8800, 9800], [7200, 9800]],
         floor_m: 0.0, ceiling_m: 8000.0}
      - {id: NFZ-B, polygon_m: [[3000, 5500], [5000, 5500], [5000, 7000], [3000, 7000]],
         floor_m: 0.0, ceiling_m: 7600.0}
      - {id: NFZ-C, polygon_m: [[11500, 3500], [13000, 3500], [13000, 6000], [11500, 6000]],
         floor_m: 0.0, ceiling_m: 7800.0}
  # Tab. 5.6: "wind forecast from t0 to t0 + 12 h". Choice: the Tatra cases' synthetic field.
  wind: {model: synthetic, speed_mps: 4.0, seed: 2, duration_s: 43200}
# The thesis does not publish its 10 cases (Tab. 5.6: "position of start and goal waypoints varies
# between the cases"; Tabs. 5.8-5.10 give metrics only). Choice: our Tatra cases' map positions
# and headings (the two boxes have the same size in degrees), each pose 400 m above the highest
# synthetic ground within 1 km of it (rounded up to 100 m), the pollution centre at 7600 m AMSL.
start: {x_m: 1500.0, y_m: 12500.0, alt_amsl_m: 6400.0, heading_deg: 90.0}
goal: {x_m: 15500.0, y_m: 12500.0, alt_amsl_m: 6600.0, heading_deg: 90.0}
# choice: above 90 % of the box (the massif's core, Everest to Changtse, stays an obstacle);
# lanes 1500 m apart as the Tatra cases
measurement: {radius_m: 2500.0, vertices: 8, alt_amsl_m: 7600.0, lane_spacing_m: 1500.0,
              lane_heading_deg: 90.0}
pollution:
  center: {x_m: 8000.0, y_m: 5000.0, alt_amsl_m: 7600.0}
  rate_per_m: 0.005                          # Tab. 5.6
margins: {horizontal_m: 100.0, vertical_m: 100.0}                # Tab. 5.5
decision: {max_waypoints_start: 3, max_waypoints_goal: 3, alt_min_m: 5600.0, alt_max_m: 9500.0,
           box_margin_m: 100.0}              # choice
criteria:
  weights: {obstacle: 0.2, length: 0.2, wind: 0.2, energy: 0.2, pollution: 0.2}   # 5.5.2
  scaling: {obstacle: 1000.0, length: 0.01, wind: 1.0, energy: 10.0, pollution: 100.0}  # choice, as the Tatra cases
  sample_step_m: 100.0
  energy_wind_aware: false                   # 5.5.2 predates 5.7.1, as the Tatra cases
optimizer: {algorithm: pso_pockets, seed: 1}
success: {ft_safety_factor: 2.5}
cases:
  - id: "1"
    start: {x_m: 1500.0, y_m: 12500.0, alt_amsl_m: 6400.0, heading_deg: 90.0}
    goal: {x_m: 15500.0, y_m: 12500.0, alt_amsl_m: 6600.0, heading_deg: 90.0}
    pollution_center: {x_m: 8000.0, y_m: 5000.0, alt_amsl_m: 7600.0}
  - id: "2"
    start: {x_m: 1000.0, y_m: 1000.0, alt_amsl_m: 5700.0, heading_deg: 0.0}
    goal: {x_m: 16000.0, y_m: 12500.0, alt_amsl_m: 6400.0, heading_deg: 0.0}
    pollution_center: {x_m: 6000.0, y_m: 8000.0, alt_amsl_m: 7600.0}
  - id: "3"
    start: {x_m: 15500.0, y_m: 1000.0, alt_amsl_m: 8000.0, heading_deg: 270.0}
    goal: {x_m: 1000.0, y_m: 12500.0, alt_amsl_m: 6300.0, heading_deg: 180.0}
    pollution_center: {x_m: 10000.0, y_m: 7000.0, alt_amsl_m: 7600.0}
  - id: "4"
    start: {x_m: 8000.0, y_m: 12500.0, alt_amsl_m: 6300.0, heading_deg: 180.0}
    goal: {x_m: 9000.0, y_m: 12800.0, alt_amsl_m: 6500.0, heading_deg: 0.0}
    pollution_center: {x_m: 9000.0, y_m: 3500.0, alt_amsl_m: 7600.0}
  - id: "5"
    start: {x_m: 1000.0, y_m: 7000.0, alt_amsl_m: 6500.0, heading_deg: 90.0}
    goal: {x_m: 15000.0, y_m: 7000.0, alt_amsl_m: 8500.0, heading_deg: 0.0}
    pollution_center: {x_m: 12000.0, y_m: 9000.0, alt_amsl_m: 7600.0}
  - id: "6"
    start: {x_m: 12000.0, y_m: 12500.0, alt_amsl_m: 7300.0, heading_deg: 225.0}
    goal: {x_m: 2000.0, y_m: 1500.0, alt_amsl_m: 5800.0, heading_deg: 0.0}
    pollution_center: {x_m: 5000.0, y_m: 4000.0, alt_amsl_m: 7600.0}
  - id: "7"
    start: {x_m: 5000.0, y_m: 12800.0, alt_amsl_m: 6400.0, heading_deg: 180.0}
    goal: {x_m: 11000.0, y_m: 12800.0, alt_amsl_m: 7100.0, heading_deg: 0.0}
    pollution_center: {x_m: 13000.0, y_m: 6500.0, alt_amsl_m: 7600.0}
  - id: "8"
    start: {x_m: 15000.0, y_m: 2000.0, alt_amsl_m: 8800.0, heading_deg: 315.0}
    goal: {x_m: 15000.0, y_m: 3500.0, alt_amsl_m: 8900.0, heading_deg: 315.0}
    pollution_center: {x_m: 4000.0, y_m: 9500.0, alt_amsl_m: 7600.0}
  - id: "9"
    start: {x_m: 3000.0, y_m: 11000.0, alt_amsl_m: 7200.0, heading_deg: 45.0}
    goal: {x_m: 14000.0, y_m: 1500.0, alt_amsl_m: 8300.0, heading_deg: 135.0}
    pollution_center: {x_m: 8000.0, y_m: 7000.0, alt_amsl_m: 7600.0}
  - id: "10"
    start: {x_m: 10000.0, y_m: 1000.0, alt_amsl_m: 6900.0, heading_deg: 0.0}
    goal: {x_m: 1000.0, y_m: 4000.0, alt_amsl_m: 5900.0, heading_deg: 90.0}
    pollution_center: {x_m: 9000.0, y_m: 10000.0, alt_amsl_m: 7600.0}
