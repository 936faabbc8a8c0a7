name: star_prism
paper: compliant-hand
role: test
shape: {type: star, n_points: 5, outer_diameter_mm: 40, inner_diameter_mm: 22}
height_mm: 40
mass_g: 30
friction: 0.5
clearance_mm: 2.5
notes: >-
  Novel test object, Table IV clearance ~2.5 mm. Five points, diameters, height, mass and
  friction are chosen. Non-convex: object and board are convex decompositions.
