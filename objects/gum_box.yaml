name: gum_box
paper: compliant-hand
role: test
shape: {type: box, width_mm: 40.5, depth_mm: 20.5}
height_mm: 50
mass_g: 30
friction: 0.4
clearance_mm: 1.0
notes: >-
  Novel test object, Table IV clearance ~1.0 mm. The paper fits test objects into the training
  holes; the size is chosen so that the cuboid's hole (41.5 x 21.5 mm) leaves 1.0 mm. Height,
  mass and friction (cardboard/plastic) are chosen.
