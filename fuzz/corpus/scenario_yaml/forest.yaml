name: forest_7
generator:
  name: forest
  seed: 7
  resolution_m: 0.1
  forest_obstacles: 120
body:
  cuboid: [0.35, 0.35, 0.075]
