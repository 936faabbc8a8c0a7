name: cylinder
paper: compliant-hand
role: train
shape: {type: cylinder, diameter_mm: 30}
height_mm: 60
mass_g: 40
friction: 0.5
clearance_mm: 1.5
notes: >-
  Training object (Sec. IV-A), 3D printed, hole clearance 1.5 mm. The paper gives no
  dimensions: diameter, height, mass (PLA print) and friction are chosen.
