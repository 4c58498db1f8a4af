# Built to have exactly parallel legs: a semi-regular 6-6 hexapod whose base-joint offset
# equals its platform-joint offset within each of the leg pairs 1-2, 3-4, 5-6
# (base_radius sin(base_spacing/2) = platform_radius sin(pi/3 - platform_spacing/2): the two
# base joints and the two platform joints of a pair are the same chord apart), so these legs
# are parallel (and equal) at every pure translation, for every value of the design
# variable.  Base radius 1.0 at platform_spacing 1.487; legs 1-2 are 0.3 m apart, axis to
# axis, at every pose: the 25 mm capsules with 10 mm clearance keep 0.24 m of margin.  Before
# the clearance row was smooth through parallelism (issue 20), IPOPT stopped here at its
# iteration limit (300, Maximum_Iterations_Exceeded); now it converges in 14 iterations, as
# without leg_clearance.
name: clearance_parallel_legs
model: hexapod
design:
  platform_spacing: {initial: 1.487, lower: 1.3, upper: 1.7}
hexapod:
  layout:
    kind: semi_regular
    base_radius: 0.5*sin(pi/3 - platform_spacing/2)/sin(0.15)
    platform_radius: 0.5
    base_spacing: 0.3
    platform_spacing: platform_spacing
platform: {euler: zyx}
poses:
  - {point: [0, 0, 1.0], euler: [0, 0, 0]}
  - {point: [0.1, 0.05, 1.1], euler: [0, 0, 0]}
  - {point: [-0.1, 0.05, 1.2], euler: [0, 0, 0]}
  - {point: [0.05, -0.1, 1.0], euler: [0, 0, 0]}
constraints:
  leg_clearance: {radius: 0.025, clearance: 0.01, pairs: all, smoothing: 0.001}
