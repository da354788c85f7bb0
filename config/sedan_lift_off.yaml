# The sedan of config/sedan_bump.yaml (same vehicle, actuators, sensors, estimator and
# laws; parameter sources in config/sedan_iso_c.yaml) over a bump large enough for the
# wheels to leave the road: a (1 - cos) bump 0.10 m high and 1 m long at 10 m/s, the
# front wheel on it for 0.1 s from t = 0.1 s, the rear 0.26 s later (wheelbase 2.6 m),
# with the physical limits on: unilateral tire contact (a tire cannot pull on the road)
# and bump and rebound stops.
#
# Road input: displacement. The wheel leaves the road on the bump's far side, where the
# road falls away faster than the wheel can follow; the tire's geometric compression
# (road height minus wheel height plus the static deflection) says when it lands again,
# so the road must enter as a height behind the tire spring (a smooth bump: its velocity,
# at most pi A v / L = 3.1 m/s, is held over each step).
#
# Travel: 70 mm in compression and 80 mm in extension from static before the elastomer
# stops engage (passenger-car values), each stop 500 kN/m per axle beyond that (about 14
# times the suspension spring), linear.
road_profile:
  ros__parameters:
    profile: haversine
    speed: 10.0             # [m/s]
    wheelbase: 2.6          # [m], a_front + a_rear
    rate_hz: 1000.0         # [Hz]
    haversine:
      amplitude: 0.10       # A [m]
      length: 1.0           # [m]
      start_distance: 1.0   # [m]: the front wheel reaches the bump at t = 0.1 s

suspension_plant:
  ros__parameters:
    rate_hz: 1000.0         # [Hz]
    duration: 3.0           # [s]: the bump and the ride-out
    body_model: coupled
    road_input: displacement  # the road height behind the tire (see above)
    limits:
      tire_contact: true    # a tire cannot pull on the road
      travel_compression: 0.07   # [m] from static to the bump stop
      travel_extension: 0.08     # [m] from static to the rebound stop
      bump_stop_stiffness: 500000.0  # [N/m] per axle
    vehicle:
      mass: 1210.0          # sprung mass [kg] (source)
      a_front: 1.13         # [m] (source)
      a_rear: 1.47          # [m] (source)
      inertia: 1920.0       # pitch [kg m^2] (source)
      k_front: 36000.0      # [N/m] 2 x 18000 (source)
      k_rear: 36000.0       # [N/m] 2 x 18000 (source)
      b_front: 3000.0       # [N s/m] our choice, 0.3 of critical
      b_rear: 2600.0        # [N s/m] our choice, 0.3 of critical
      wheel_mass_front: 90.0     # [kg] 2 x 45 (source)
      wheel_mass_rear: 90.0      # [kg] 2 x 45 (source)
      k_tire_front: 400000.0     # [N/m] 2 x 200000 (source)
      k_tire_rear: 400000.0      # [N/m] 2 x 200000 (source)
      b_tire_front: 0.0
      b_tire_rear: 0.0
    # Active system: 1 ms acquisition, 1 ms actuator dead time (plus the processing delays
    # below: loop delay 4 ms), first-order lag at 10 Hz (time constant 16 ms), 3 kN per axle (two 1.5 kN
    # corner actuators) and 60 kN/s.
    sensor_delay: 0.001     # [s]
    actuator_delay: 0.001   # [s]
    actuator:
      bandwidth: 10.0       # [Hz]
      max_force: 3000.0     # [N]
      max_rate: 60000.0     # [N/s]
    # Automotive-grade MEMS IMU and suspension sensors (standard deviations per sample at
    # 1 kHz).
    sensors:
      pitch_noise: 0.0005          # [rad]
      pitch_rate_noise: 0.002      # [rad/s]
      accel_noise: 0.05            # [m/s^2]
      deflection_noise: 0.0005     # [m]
      deflection_rate_noise: 0.01  # [m/s]
      strut_force_noise: 20.0      # [N]
      force_noise: 0.0             # unused: the observer does not read a road-force sensor
      seed: 7

bump_estimator:
  ros__parameters:
    method: observer        # no direct road-force measurement
    observer:
      road_rate: 200.0      # [m/s^2]: how fast the road velocity may change (the bump's
                            # acceleration peaks at 2 pi^2 A v^2 / L^2 = 197 m/s^2)
    processing_delay: 0.001 # [s]

suspension_controller:
  ros__parameters:
    law: skyhook
    active: true
    processing_delay: 0.001 # [s]
    gain: 1.0
    skyhook:
      damping: 2000.0
      damper_compensation: 1500.0
    lqr:
      weight_accel: 1.0
      weight_pitch: 1000.0
      weight_travel: 100.0
      weight_force: 1.0e-7
      actuator_bandwidth: 10.0
    preview:
      speed: 10.0           # [m/s], used only when the road follows odometry
      lead: 0.016
