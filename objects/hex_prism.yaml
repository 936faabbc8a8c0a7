name: hex_prism
paper: compliant-hand
role: train
shape: {type: prism, n_sides: 6, across_flats_mm: 30}
height_mm: 60
mass_g: 50
friction: 0.5
clearance_mm: 1.5
notes: >-
  Training object (Sec. IV-A), clearance 1.5 mm. Size across flats, height, mass and friction
  are chosen.
