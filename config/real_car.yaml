# The estimator and controller on a real car: no plant node, no road_profile node.
#
#   ros2 run active_suspension estimator --ros-args --params-file config/real_car.yaml \
#     -r sensors/imu:=/imu/data -r sensors/suspension:=/joint_states
#   ros2 run active_suspension controller --ros-args --params-file config/real_car.yaml \
#     -r effort_controller/commands:=/suspension_effort_controller/commands
#
# What the car gives (README, "In a vehicle stack"): sensor_msgs/Imu from its IMU driver
# at the mass centre (specific force, +9.81 m/s^2 on z at rest, REP 145; the pitch is read
# from the orientation's z-y-x angles), sensor_msgs/JointState from a
# joint_state_broadcaster with the strut deflections and rates and the actuators' force
# readings among all of its joints (named below); what it takes: the commands of a
# ros2_control forward command controller of effort interfaces (std_msgs/Float64MultiArray,
# one effort per joint in its order), besides actuator/command.
#
# suspension_plant below is no node that runs: it is the vehicle description the
# estimator's and controller's model_file points to (the sedan of config/sedan_iso_c.yaml:
# measure your car's masses, inertia, axle distances, springs, dampers and tires, its
# actuators' lag, limits and dead time, and its sensors' noise, and put them here). Its
# clock_mode realtime: the nodes step on the car's sensor stamps.
suspension_plant:
  ros__parameters:
    clock_mode: realtime
    rate_hz: 1000.0         # [Hz]: the rate of the sensor messages
    body_model: coupled
    road_input: displacement
    vehicle:
      mass: 1210.0          # sprung mass [kg]
      a_front: 1.13         # [m] mass centre to front axle
      a_rear: 1.47          # [m] mass centre to rear axle
      inertia: 1920.0       # pitch [kg m^2]
      k_front: 36000.0      # [N/m] per axle (both wheels)
      k_rear: 36000.0       # [N/m]
      b_front: 3000.0       # [N s/m]
      b_rear: 2600.0        # [N s/m]
      wheel_mass_front: 90.0     # [kg] per axle
      wheel_mass_rear: 90.0      # [kg]
      k_tire_front: 400000.0     # [N/m] per axle
      k_tire_rear: 400000.0      # [N/m]
      b_tire_front: 0.0
      b_tire_rear: 0.0
    sensor_delay: 0.001     # [s] acquisition: the IMU's and the joint states' age
    actuator_delay: 0.001   # [s] the actuators' dead time
    actuator:
      bandwidth: 10.0       # [Hz] first-order lag
      max_force: 3000.0     # [N] per axle
      max_rate: 60000.0     # [N/s]
    sensors:                # standard deviations per sample: the filter's noise model
      pitch_noise: 0.0005          # [rad]
      pitch_rate_noise: 0.002      # [rad/s]
      accel_noise: 0.05            # [m/s^2]
      deflection_noise: 0.0005     # [m]
      deflection_rate_noise: 0.01  # [m/s]
      strut_force_noise: 20.0      # [N]

bump_estimator:
  ros__parameters:
    model_file: package://active_suspension/config/real_car.yaml
    method: observer        # a car has no road-force sensor
    observer:
      road_rate: 2.0        # [m/s^2]
    processing_delay: 0.001 # [s]
    # The joint_state_broadcaster's names: front strut, rear strut, front actuator, rear
    # actuator (its other joints are ignored).
    sensors.suspension_joints: >-
      front_suspension_joint, rear_suspension_joint,
      front_actuator_joint, rear_actuator_joint

suspension_controller:
  ros__parameters:
    model_file: package://active_suspension/config/real_car.yaml
    law: skyhook
    active: true
    processing_delay: 0.001 # [s]
    skyhook:
      damping: 2000.0
      damper_compensation: 1500.0
    # The forward command controller's joints parameter, in its order.
    effort_command:
      joints: front_actuator_joint, rear_actuator_joint
      front_joint: front_actuator_joint
      rear_joint: rear_actuator_joint

ride_monitor:
  ros__parameters:
    model_file: package://active_suspension/config/real_car.yaml
    sensors.suspension_joints: front_suspension_joint, rear_suspension_joint
    advice:
      limit: 0.315          # [m/s^2] ISO 2631-1 Annex C, "not uncomfortable"
