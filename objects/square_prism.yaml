name: square_prism
paper: compliant-hand
role: train
shape: {type: box, width_mm: 30, depth_mm: 30}
height_mm: 60
mass_g: 55
friction: 0.5
clearance_mm: 1.5
notes: >-
  Training object (Sec. IV-A), clearance 1.5 mm. Side, height, mass and friction are chosen.
