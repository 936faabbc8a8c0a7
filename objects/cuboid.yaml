name: cuboid
paper: compliant-hand
role: train
shape: {type: box, width_mm: 40, depth_mm: 20}
height_mm: 60
mass_g: 50
friction: 0.5
clearance_mm: 1.5
notes: >-
  Training object (Sec. IV-A), 3D printed, clearance 1.5 mm. Cross-section, height, mass and
  friction are chosen (not given in the paper).
