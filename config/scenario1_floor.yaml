# Paper scenario 1: one Gen3 on the ground, the floor as the environment.
name: scenario1_floor
description: One Kinova Gen3 on the floor; random waypoints on a 0.9 m sphere about the shoulder.
rate: 1000                      # control rate [Hz]
arms:
  - name: arm
    description: gen3/gen3.urdf
    collision: gen3/gen3_collision.yaml
    base: {position: [0, 0, 0], rpy: [0, 0, 0]}
    # Kinova's "home": 0, 15, 180, -130, 0, 55, 90 deg
    q_init: [0.0, 0.2618, 3.1416, -2.2689, 0.0, 0.9599, 1.5708]
environment:
  - {name: floor, type: halfspace, normal: [0, 0, 1], offset: 0}
controller:
  d_buff: 0.02                  # [m]
  d_infl: 0.15                  # [m]
  xi: 100                       # velocity damper [1/s]; see README (witness switching)
  acceleration_limit: 10        # [rad/s^2]; joints also brake before their position limits
  collision_deceleration: 1     # [m/s^2]; pairs slow down before d_buff
  jerk_limit: 100               # [rad/s^3]; smooth reference: joint limits approached jerk-limited
  collision_jerk: 4             # [m/s^3]; collision rows engage jerk-limited too
  follow_jerk: 95              # [rad/s^3]; the reference follows the QP optimum jerk-limited (README)
  pose_gain_position: 10        # [1/s]
  pose_gain_orientation: 10     # [1/s]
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
  centre: [0, 0, 0]             # the base: the shoulder is 0.285 m above it, so the sphere
                                # runs from well inside the reach (top) to beyond it (sides)
  radius: 0.9
  min_height: 0.05              # not under the floor
  duration: 15
  seed: 1
