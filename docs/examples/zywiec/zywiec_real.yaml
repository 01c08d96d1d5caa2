# The Zywiec mission of gcs/scenarios/zywiec.yaml on a map built from real inputs (README, "Plan a
# real mission"): a GeoTIFF DEM, a GFS GRIB2 forecast, OpenAir and ED-269 zones. Only the map
# section and the ids differ from the shipped scenario; paths are relative to this file.
version: 1
id: ZywiecRealInputs
description: Smog profiling over Zywiec on a GeoTIFF DEM, a GFS forecast and OpenAir / ED-269 zones
map:
  # Built by `stratos-gcs map build ... -o zywiec.stmap` (terrain, airspace, GFS wind of
  # 2011-01-15 12 UTC, pollution peak): the bundle carries all layers and its wind's UTC time.
  bundle: zywiec.stmap
# Tab. 5.24: start (-400, -200, 518, -3/4 pi), goal (100, 200, 544, pi/4), map-frame metres.
# Choice: the thesis headings read as clockwise from north, so -3/4 pi = 225 deg (south-west).
start: {x_m: -400.0, y_m: -200.0, alt_amsl_m: 518.0, heading_deg: 225.0}
goal: {x_m: 100.0, y_m: 200.0, alt_amsl_m: 544.0, heading_deg: 45.0}
# The thesis does not give the polygon. Choice: 8 vertices on a 3000 m circle, east-west lanes
# 1500 m apart (>= 2 x the wind-safe turn radius, > 2 R_min = 939 m), flown at 900 m AMSL: the
# lane turns reach ~3.7 km from the centre in the SIL, where the highest ground is 597 m on the
# tile and 740 m on the synthetic fallback terrain (seed 4); at 750 m the MIL flight touched the
# 100 m margin there (NCOL 21), at 800 m the SIL flight did (NCOL 4). 490 m above the NFZ.
measurement: {radius_m: 3000.0, vertices: 8, alt_amsl_m: 900.0, lane_spacing_m: 1500.0,
              lane_heading_deg: 90.0}
# Tab. 5.24: explicit linear model, growth 0.005 / m from the centre at 49.685 N 19.19 E 348 m.
pollution:
  center: {lat_deg: 49.685, lon_deg: 19.19, alt_amsl_m: 348.0}
  rate_per_m: 0.005
# kinematics: the Twin Stratos profile (shared/flight/params.py: climb <= 2 deg, dive <= 15 deg)
# Tab. 5.24; choice: no vertical planning buffer, the thesis start is only 8 m above NFZ + margin
margins: {horizontal_m: 200.0, vertical_m: 100.0, planning_buffer_v_m: 0.0}
decision:
  max_waypoints_start: 3       # choice (the thesis: "a parameter of GPP")
  max_waypoints_goal: 3        # choice
  alt_min_m: 450.0             # choice: control waypoints between 450 and 1500 m AMSL
  alt_max_m: 1500.0
  box_margin_m: 200.0          # choice: = the horizontal margin
criteria:
  # 5.7.1: the wind heuristics are merged into the wind-aware energy criterion, so the wind
  # weight is 0; the other four are balanced (choice, as Tab. 5.6's 0.2 each).
  weights: {obstacle: 0.25, length: 0.25, wind: 0.0, energy: 0.25, pollution: 0.25}
  # Scaling factors s_f (the thesis: "adjusted empirically"). Choice: 1000 per colliding sample,
  # 0.01 per metre, 1 per wind term, 10 per Wh, 100 per unit of pollution cost (0.5 per metre of
  # offset from the pollution centre): a collision dominates everything, 1 km of path ~ 10,
  # 1 Wh ~ 10, 100 m of polygon offset ~ 50.
  scaling: {obstacle: 1000.0, length: 0.01, wind: 1.0, energy: 10.0, pollution: 100.0}
  sample_step_m: 100.0         # choice: the Dubins sampling density of c_o, c_w, c_e (= NPTS)
  energy_wind_aware: true      # 5.7.1
optimizer:
  # Tab. 5.24 used ACO_R; our reproduction of 5.5.2 (bench/gpp.py) ranks pso_pockets first
  algorithm: pso_pockets
  seed: 1
success:
  ft_safety_factor: 2.5        # 5.7.2: s_m = 2.0 + 0.5 per measurement site
  # eq. (5.11) over our global waypoints gives the FT bound (the thesis's 2964 s is for its own
  # polygon, which it does not publish).
