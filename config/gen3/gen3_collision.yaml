# Collision model of the Kinova Gen3 7-DOF (gen3.urdf): capsules in each link's frame.
#
# How the capsules were chosen: each link's segment runs from its own joint origin to the next
# joint origin (the numbers of gen3.urdf), so consecutive capsules meet at every joint centre and
# the chain is covered without gaps. Radii envelope the actuator housings with a margin of about
# 10 mm: housings are about 0.09-0.10 m across on joints 1-4 (radius 0.06 m) and 0.07-0.08 m on
# joints 5-7 (radius 0.045 m); the forearm narrows towards joint 5 (0.055 m). The base capsule
# ends at the floor (its lower end cap touches z = 0 of the base frame). The bracelet capsule
# covers the flange 0.0615 m out and about 10 mm beyond it.
#
# Pairs: parent-child links are always skipped (they meet at the joint). The pairs listed under
# `exclude` are one link apart across a joint whose position limit keeps them apart on the real
# arm (joint 2 for base/half-arm 1, joint 4 for the two pairs around the elbow, joint 6 for the
# two wrist pairs); the conservative capsules touch only within a few millimetres of those limits,
# and the joint limits are hard bounds of the QP, so these pairs would only shrink the usable
# range. The forearm/wrist-2 pair is the extreme case: the wrist-1 link between them is 0.106 m
# long, only 6 mm more than their radii, so their capsules are within d_buff of each other in
# every configuration.
robot: gen3
links:
  base_link:
    - {type: capsule, from: [0, 0, 0.06], to: [0, 0, 0.15643], radius: 0.06}
  Shoulder_Link:
    - {type: capsule, from: [0, 0, 0], to: [0, 0.005375, -0.12838], radius: 0.06}
  HalfArm1_Link:
    - {type: capsule, from: [0, 0, 0], to: [0, -0.21038, -0.006375], radius: 0.06}
  HalfArm2_Link:
    - {type: capsule, from: [0, 0, 0], to: [0, 0.006375, -0.21038], radius: 0.06}
  ForeArm_Link:
    - {type: capsule, from: [0, 0, 0], to: [0, -0.20843, -0.006375], radius: 0.055}
  SphericalWrist1_Link:
    - {type: capsule, from: [0, 0, 0], to: [0, 0.00017505, -0.10593], radius: 0.045}
  SphericalWrist2_Link:
    - {type: capsule, from: [0, 0, 0], to: [0, -0.10593, -0.00017505], radius: 0.045}
  Bracelet_Link:
    - {type: capsule, from: [0, 0, 0], to: [0, 0, -0.025], radius: 0.045}
exclude:
  - [base_link, HalfArm1_Link]
  - [HalfArm1_Link, ForeArm_Link]
  - [HalfArm2_Link, SphericalWrist1_Link]
  - [ForeArm_Link, SphericalWrist2_Link]
  - [SphericalWrist1_Link, Bracelet_Link]
