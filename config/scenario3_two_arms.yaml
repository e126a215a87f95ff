# Paper scenario 3: two Gen3 arms on a common beam, 0.4 m apart; waypoints on a 0.9 m sphere
# centred between them. The arms must avoid each other.
name: scenario3_two_arms
description: Two Kinova Gen3 arms on a beam 0.4 m apart, avoiding each other.
rate: 1000
arms:
  - name: left
    description: gen3/gen3.urdf
    collision: gen3/gen3_collision.yaml
    base: {position: [0, 0.2, 0], rpy: [0, 0, 0]}
    q_init: [0.0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 1.5708]
  - name: right
    description: gen3/gen3.urdf
    collision: gen3/gen3_collision.yaml
    base: {position: [0, -0.2, 0], rpy: [0, 0, 0]}
    q_init: [0.0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 1.5708]
environment:
  # The beam the two bases stand on: 1.0 m along y, 0.1 m wide, 0.05 m deep, top face at z = 0.
  - {name: beam, type: box, pose: {position: [0, 0, -0.025]}, half_extents: [0.05, 0.5, 0.025]}
controller:
  d_buff: 0.02
  d_infl: 0.15
  xi: 100                       # velocity damper [1/s]; see README (witness switching)
  acceleration_limit: 10        # [rad/s^2]; joints also brake before their position limits
  collision_deceleration: 1     # [m/s^2]; pairs slow down before d_buff
  jerk_limit: 100               # [rad/s^3]; smooth reference: joint limits approached jerk-limited
  collision_jerk: 0             # [m/s^3]; off: the rows' profile costs 1.4x (two arms), 1.7x (four) the cycle (README)
  follow_jerk: 95              # [rad/s^3]; the reference follows the QP optimum jerk-limited (README)
  pose_gain_position: 10
  pose_gain_orientation: 10
  damping: 1.0e-3
  smoothing: 1.0e-2
  posture: 1.0e-4
  profile: quintic
lcm:
  url: "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
sim:
  physics_rate: 1000            # [Hz]
  # joint servo (PD + computed-torque feed-forward), per joint: MuJoCo Menagerie's Gen3 gains
  servo_stiffness: [2000, 2000, 2000, 2000, 500, 500, 500]  # [N m/rad]
  servo_damping: [100, 100, 100, 100, 50, 50, 50]           # [N m s/rad]
  mass_scale: 1.05              # model mismatch: the sim 5 % heavier than its controller's model
  joint_friction: 0.01          # [N m] dry friction, unmodelled by the controller
  joint_damping: 0.05           # [N m s/rad] viscous damping, unmodelled
waypoints:
  centre: [0, 0, 0]             # on the beam, between the two bases
  radius: 0.9
  min_height: 0.05              # not under the beam
  duration: 15
  seed: 1
