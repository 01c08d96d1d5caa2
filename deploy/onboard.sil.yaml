# A TEST CONFIG: the onboard daemon against the SIL autopilot on this machine (starts as is):
#   stratos-sil --connect udpout:127.0.0.1:14540 --home 49.685,19.19,400 --start 49.685,19.19,1200,90
#   stratos-onboard run --config deploy/onboard.sil.yaml
# The GCS connects to tcp/127.0.0.1:7501 and signs with deploy/sil-keys/gcs_key.pem: a published key,
# so anyone can command a vehicle that trusts it. Never fly with this file.
test_config: true                      # says so; a production config leaves it out (false)
vehicle_id: ts1
mavlink:
  url: "udpin://127.0.0.1:14540"      # the SIL sends to us (udpout:127.0.0.1:14540)
  connect_timeout_s: 5
zenoh:
  listen: ["tcp/127.0.0.1:7501"]
  lease_ms: 1000                       # silent GCS loss seen in about 1 s (zenoh.md)
link:
  grace_s: 10                          # then the onboard RTH is planned
  presence: signed_heartbeats          # `stratos-gcs link` sends them (the default)
  heartbeat_timeout_s: 1.5
security:
  trusted_keys:
    - path: sil-keys/gcs_key.pub.pem   # relative to this file
  replay_window_s: 30
  trusted_time: system                 # the SIL machine's clock (on an aircraft: auto, see onboard/core/clock.py)
cache_dir: /tmp/stratos-onboard-sil
home:                                  # RTH goal: landing approach pose at Zywiec, above terrain + margin
  lat_deg: 49.685
  lon_deg: 19.19
  alt_amsl_m: 1100
  heading_deg: 270
planner:
  # name: rrtstar                      # onboard.lpp planner; default: the LPP's anytime RRTConnect portfolio
  budget_s: 10
  lookahead_s: 5
  max_attempts: 3
  retry_s: 5
  hold_min_alt_amsl_m: 1000
telemetry:
  rate_hz: 2
log:
  level: INFO
