# A bare 2 m x 2 m pen: the walls and nothing else.
name: empty
bounds: [-1.0, -1.0, 1.0, 1.0]
start: {x: 0.0, y: 0.0, yaw: 0}
