name: hollow_box
paper: compliant-hand
role: test
shape: {type: box, width_mm: 30, depth_mm: 30}
height_mm: 45
mass_g: 20
friction: 0.45
clearance_mm: 1.5
notes: >-
  Novel test object, Table IV clearance ~1.5 mm (fits the square prism's hole). Hollow: only
  its outer walls touch the hole, so collision is the outer box and the low mass stands for the
  empty inside. Height, mass and friction are chosen.
