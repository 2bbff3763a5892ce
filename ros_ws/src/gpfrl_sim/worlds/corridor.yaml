# A corridor 0.25 m wide with a bend and a pillar: wall following and narrow passages.
name: corridor
bounds: [-1.0, -0.6, 1.0, 0.6]
walls:
  - {from: [-1.0, 0.125], to: [0.4, 0.125]}
  - {from: [-0.75, -0.125], to: [0.65, -0.125]}
  - {from: [0.65, -0.125], to: [0.65, 0.6]}
  - {from: [0.4, 0.125], to: [0.4, 0.6]}
cylinders:
  - {center: [-0.2, -0.4], radius: 0.05}
start: {x: -0.6, y: 0.0, yaw: 0}
