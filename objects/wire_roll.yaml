name: wire_roll
paper: compliant-hand
role: test
shape: {type: tube, outer_diameter_mm: 31.25, inner_diameter_mm: 12}
height_mm: 40
mass_g: 80
friction: 0.4
clearance_mm: 0.25
notes: >-
  Novel test object, Table IV clearance ~0.25 mm; outer diameter chosen to leave 0.25 mm in
  the cylinder's 31.5 mm hole. The bore never touches the board, so collision uses the outer
  wall; mass stands for the wire. Bore, height, mass and friction are chosen.
