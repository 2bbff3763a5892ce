# A walled arena with obstacles, like the dissertation's obstacle-avoidance experiments
# (section 6.4): a 1.2 m x 1.0 m pen, white walls, boxes and cylinders spread over it so that
# the robot meets one within about half a metre of travel in any direction.
name: arena
bounds: [-0.6, -0.5, 0.6, 0.5]
walls:
  - {from: [0.6, 0.1], to: [0.35, 0.1]}   # a spur from the right-hand wall
boxes:
  - {center: [-0.3, 0.25], size: [0.15, 0.10], yaw: 20}
  - {center: [0.25, -0.25], size: [0.12, 0.12], yaw: 45}
  - {center: [-0.35, -0.3], size: [0.20, 0.05], yaw: -10}
cylinders:
  - {center: [0.1, 0.3], radius: 0.04}
  - {center: [-0.05, -0.3], radius: 0.03}
floor: {reading: 2000, noise: 0.02}
ground_patches:
  - {center: [0.45, -0.35], radius: 0.06, reading: 400}   # a dark spot (a "charger")
ambient: {reading: 4000, noise: 0.01}
start: {x: 0.0, y: 0.0, yaw: 90}
