name: elliptical_cylinder
paper: compliant-hand
role: train
shape: {type: ellipse, major_mm: 40, minor_mm: 24}
height_mm: 60
mass_g: 45
friction: 0.5
clearance_mm: 1.5
notes: >-
  Training object (Sec. IV-A), clearance 1.5 mm. Axes, height, mass and friction are chosen.
