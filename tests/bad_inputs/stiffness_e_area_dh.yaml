design:
  d1: {initial: 0.3, lower: 0.1, upper: 1.0}
joints: [t1, t2, t3, t5, t6, t7]
actuators: [q1]
matrices:
  A1: {theta: t1, s: 1, alpha: pi/2}
  A2: {theta: t2, a: d1, alpha: -pi/2}
  A3: {theta: t3, s: 0.2, alpha: pi/3}
  A4: {s: q1, alpha: pi/2}
  A5: {theta: t5, a: 0.2, alpha: pi/2}
  A6: {theta: t6, s: 0.4, alpha: -pi/4}
  A7: {theta: t7, a: 0.5, alpha: 0.7}
loops:
  - [A1, A2, A3, A4, A5, A6, A7]
platform:
  frame: {loop: 1, after: A4}
legs:
  - {base: {loop: 1, after: A1}, platform: {loop: 1, after: A4}}
poses:
  - q: [1.5]
stiffness:
  leg: {E: 2.1e11, area: 1.0e-4}
