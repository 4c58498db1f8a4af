# hexapod_calibration_calibrated: written by pm-calibrate from 50 measurements of hexapod_calibration.
# Joint centres, leg offsets and the platform point are the drawing's plus the identified
# deviations (a semi_regular layout is written as explicit legs; design variables are fixed at
# their initial values).  Identified leg offsets, added to hexapod.offsets (leg length =
# sign * (q + offset)): leg_offset_q1 -1.76713e-06, leg_offset_q2 2.78357e-05, leg_offset_q3 2.40301e-05, leg_offset_q4 4.68681e-05, leg_offset_q5 3.24519e-05, leg_offset_q6 -4.68847e-05.
# Not identifiable from the measurements, left at the drawing:
#   a shift of the platform frame along its x axis: every platform joint and the platform point P moved together
#   a shift of the platform frame along its y axis: every platform joint and the platform point P moved together
#   a shift of the platform frame along its z axis: every platform joint and the platform point P moved together
name: hexapod_calibration_calibrated
model: hexapod
description: hexapod_calibration with the geometric deviations identified by pm-calibrate from 50 full-pose measurements (rank
  42 of 45 parameters).
hexapod:
  leg_type: UPS
  signs: [1, 1, 1, 1, 1, 1]
  offsets: [-1.7671258746117617e-06, 2.7835705544549254e-05, 2.4030123515244536e-05, 4.6868143821309306e-05, 3.245194265634218e-05,
    -4.688473987688476e-05]
  legs:
  - base: [0.49003106159548065, -0.09932960887420679, -1.3611493251203448e-06]
    platform: [0.18714345900060866, -0.2344834833596611, 4.3826540689893965e-06]
    type: UPS
  - base: [0.49004628269208483, 0.09931384386247998, -1.6325828883920228e-05]
    platform: [0.18714410927012134, 0.23447684440385247, -1.6361453007036442e-05]
    type: UPS
  - base: [-0.15898361865979355, 0.4740463994808781, -1.9801232053159158e-05]
    platform: [0.10948671601122388, 0.27930375676407965, -1.7544313355865216e-05]
    type: UPS
  - base: [-0.3310617681343376, 0.37476148350028227, -3.253453491808367e-05]
    platform: [-0.2966290786065381, 0.044830781908366056, -7.250710951006033e-06]
    type: UPS
  - base: [-0.33104263531870515, -0.37471650279156793, -2.8443010179236772e-05]
    platform: [-0.2966415750610659, -0.044815446094673805, 1.6133984069107475e-05]
    type: UPS
  - base: [-0.15895818293032327, -0.4740399537615166, 2.8345009703522617e-05]
    platform: [0.10949815355362456, -0.2793140940804286, 2.253879173271348e-05]
    type: UPS
platform:
  point: [-4.460419936029973e-05, 4.101146163476272e-05, 0.04995252618607743]
  euler: zyx
poses: []
workspace:
  grid:
    x: [-0.1, 0.1, 3]
    y: [-0.1, 0.1, 3]
    z: [0.5, 0.7, 3]
  orientations:
  - [0, 0, 0]
  - [0.2, 0, 0]
  - [-0.2, 0, 0]
  - [0, 0.2, 0]
  - [0, -0.2, 0]
  - [0, 0, 0.2]
  - [0, 0, -0.2]
constraints:
  stroke:
  - [0.4, 0.9]
  - [0.4, 0.9]
  - [0.4, 0.9]
  - [0.4, 0.9]
  - [0.4, 0.9]
  - [0.4, 0.9]
tolerances:
  distribution: uniform
  classes: {joint_centres: 2.0e-05, leg_offsets: 1.0e-05, platform_point: 0.0001}
  monte_carlo: {samples: 0}
