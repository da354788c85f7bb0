# The sedan on the ISO 8608 class C road (config/sedan_iso_c.yaml, the same car, road and
# active system) with road preview from perception: the road_profile node plays a
# forward-looking road sensor (road/preview: 100 captures a second of the road 0.5 to 10 m
# ahead of the mass centre in 5 cm bins, 20 ms latency, 1 mm height noise) and the preview
# law feeds forward at the front the road velocity the front wheel meets when the command
# acts, the rear from the front's wheelbase history. README "Road preview from perception"
# has its gain. perception.front_offset must equal vehicle.a_front (checked offline).
#
road_profile:
  ros__parameters:
    profile: iso8608
    speed: 20.0             # [m/s]
    wheelbase: 2.6          # [m], a_front + a_rear
    rate_hz: 1000.0         # [Hz]
    iso8608:
      road_class: C         # Gd(n0) = 256e-6 m^3 (geometric mean of class C)
      seed: 2026
      min_frequency: 0.011  # [cycles/m]: 0.22 Hz at 20 m/s
      max_frequency: 2.83   # [cycles/m]: 57 Hz at 20 m/s, above wheel hop
      frequency_count: 1000
      start_distance: 0.0
    perception:
      enabled: true
      rate: 100.0           # [Hz] captures
      near: 0.5             # [m] ahead of the mass centre
      range: 10.0           # [m]
      resolution: 0.05      # [m]
      latency: 0.02         # [s] capture to message
      noise: 0.001          # [m] height noise (standard deviation)
      seed: 1
      front_offset: 1.13    # [m] = suspension_plant vehicle.a_front

suspension_plant:
  ros__parameters:
    rate_hz: 1000.0         # [Hz]
    duration: 30.0          # [s]: 600 m of road, about 35 periods of the body modes
    body_model: coupled
    road_input: displacement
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
      road_rate: 2.0        # [m/s^2]: how fast the road velocity may change
    processing_delay: 0.001 # [s]

suspension_controller:
  ros__parameters:
    law: preview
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
      speed: 20.0           # [m/s], used only when the road follows odometry
      lead: 0.016           # [s] the rear's wheelbase feed-forward
      front_source: perception
      rear_source: wheelbase
      perception_lead: 0.0  # [s]
      span: 1.0             # [m] road velocity over this length of previewed road
      max_age: 0.1          # [s] older previews: wheelbase preview (counted)
