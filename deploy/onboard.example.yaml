# The onboard daemon on the aircraft: copy to /etc/stratos/onboard.yaml (`stratos-onboard
# install-unit` does) and fill in the vehicle, the autopilot port, the ground station's key and
# home. `stratos-onboard check-config /etc/stratos/onboard.yaml` checks it (the unit does too,
# before every start). Every key is documented in onboard/config.py.
vehicle_id: ts1
mavlink:
  # The autopilot's TELEM port on a serial line of the companion computer (the unit allows
  # /dev/ttyS*, ttyAMA*, ttyACM*, ttyUSB*); or, behind mavlink-router, udpin://127.0.0.1:14540.
  url: "serial:///dev/ttyS1:921600"
  connect_timeout_s: 10
  # Asked of the autopilot on this link at each connection (SET_MESSAGE_INTERVAL, per link in
  # PX4: the ground station's link keeps its rates): position 4 Hz, attitude 2 Hz, GPS 1 Hz.
  # PX4's onboard mode would otherwise stream 50-100 Hz here. 0: leave the autopilot's rates.
  stream_rate_hz: 4
zenoh:
  listen: ["tcp/0.0.0.0:7447"]         # the GCS connects here over the radio link
  lease_ms: 1000                       # a silent GCS is seen in about 1 s
  # mTLS: only the ground station's certificate may connect (files under /etc/stratos/keys,
  # LoadCredential= lines in the unit):
  # tls:
  #   root_ca: ${CREDENTIALS_DIRECTORY}/ca.pem
  #   certificate: ${CREDENTIALS_DIRECTORY}/uav.pem
  #   private_key: ${CREDENTIALS_DIRECTORY}/uav.key
  #   mtls: true
link:
  grace_s: 10                          # LOST this long after the GCS goes silent: return home
security:
  trusted_keys:                        # the GCS public key(s): `stratos-gcs keys generate`
    - path: ${CREDENTIALS_DIRECTORY}/gcs_key.pub.pem
  replay_window_s: 30
cache_dir: /var/lib/stratos-onboard    # the unit's StateDirectory=
home:                                  # the RTH goal: the landing approach pose, AMSL
  lat_deg: 49.685
  lon_deg: 19.19
  alt_amsl_m: 1100
  heading_deg: 270
planner:
  budget_s: 10
  lookahead_s: 5
  max_attempts: 3
  retry_s: 5
  hold_min_alt_amsl_m: 1000
telemetry:
  rate_hz: 2
autopilot:                             # PX4 parameters, checked at every connection (deploy/README.md)
  on_param_mismatch: refuse            # refuse | set | warn | off
  loiter_radius_m: 500                 # NAV_LOITER_RAD when setting it
  rtl_return_alt_m: 150                # RTL_RETURN_ALT at least
faults:                                # autopilot faults (README: the daemon and the autopilot)
  gps_loss: wait                       # wait | hold: no plan on a stale position either way
  frozen_telemetry: {after_s: 3, action: wait}
  energy: {capacity_wh: 0, reserve_wh: 30, detour_factor: 1.3, action: rth}   # capacity_wh: the pack's (0: off)
log:
  level: INFO
