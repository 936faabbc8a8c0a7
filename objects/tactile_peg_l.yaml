name: tactile_peg_l
paper: tactile
role: peg L
shape: {type: box, width_mm: 27, depth_mm: 27}
height_mm: 50
mass_g: 40
friction: 0.5
clearance_mm: 1.0
other_clearances_mm: [0.5, 2.0]
head: {wider_by_mm: 8, height_mm: 10}
groove: {width_mm: 2, depth_mm: 1.5}
notes: >-
  Square peg L of the tactile paper (Sec. V-A: sizes {17, 22, 27} mm for {S, M, L}, head
  8 mm larger, holes with 0.5 / 1.0 / 2.0 mm clearance; the text also calls the 17 mm peg
  "medium", we follow the size list). Select a clearance with scene.hole.clearance_mm. Shaft
  height, head height, mass (PLA print) and friction are chosen; the grooves on the peg's faces
  are visual features for the tactile sensor and do not touch the hole; their width (2 mm) and
  depth (1.5 mm) are chosen.
