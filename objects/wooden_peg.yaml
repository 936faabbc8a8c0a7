name: wooden_peg
paper: collaborative
role: wood-rubber pair
shape: {type: cylinder, diameter_mm: 16.5}
height_mm: 100
mass_g: 13
friction: 0.8
clearance_mm: 1.5
notes: >-
  Wooden peg 16.5 mm in a rubber hole 18 mm (Sec. V): 1.5 mm total clearance. Length chosen
  (100 mm); mass from wood density; wood on rubber friction chosen (0.8), much higher than the
  steel pair's. The rubber's compliance is not modelled (rigid board).
