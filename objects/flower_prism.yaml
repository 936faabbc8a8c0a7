name: flower_prism
paper: compliant-hand
role: test
shape: {type: flower, n_petals: 5, outer_diameter_mm: 40, petal_depth_mm: 7}
height_mm: 30
mass_g: 25
friction: 0.5
clearance_mm: 0.5
notes: >-
  Novel test object from a shape-sorting toy, Table IV clearance ~0.5 mm. Petal count and
  size, height, mass and friction are chosen. Non-convex: convex decompositions.
