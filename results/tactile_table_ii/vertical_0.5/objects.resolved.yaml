tactile_peg_s:
  name: tactile_peg_s
  paper: tactile
  role: peg S
  shape:
    type: box
    width_mm: 17.0
    depth_mm: 17.0
  height_mm: 50.0
  mass_g: 15.0
  friction: 0.5
  clearance_mm: 1.0
  other_clearances_mm:
  - 0.5
  - 2.0
  head:
    wider_by_mm: 8.0
    height_mm: 10.0
  groove:
    width_mm: 2.0
    depth_mm: 1.5
  simulated_clearance_mm: null
  notes: 'Square peg S of the tactile paper (Sec. V-A: sizes {17, 22, 27} mm for {S,
    M, L}, head 8 mm larger, holes with 0.5 / 1.0 / 2.0 mm clearance; the text also
    calls the 17 mm peg "medium", we follow the size list). Select a clearance with
    scene.hole.clearance_mm. Shaft height, head height, mass (PLA print) and friction
    are chosen; the grooves on the peg''s faces are visual features for the tactile
    sensor and do not touch the hole; their width (2 mm) and depth (1.5 mm) are chosen.'
tactile_peg_m:
  name: tactile_peg_m
  paper: tactile
  role: peg M
  shape:
    type: box
    width_mm: 22.0
    depth_mm: 22.0
  height_mm: 50.0
  mass_g: 25.0
  friction: 0.5
  clearance_mm: 1.0
  other_clearances_mm:
  - 0.5
  - 2.0
  head:
    wider_by_mm: 8.0
    height_mm: 10.0
  groove:
    width_mm: 2.0
    depth_mm: 1.5
  simulated_clearance_mm: null
  notes: 'Square peg M of the tactile paper (Sec. V-A: sizes {17, 22, 27} mm for {S,
    M, L}, head 8 mm larger, holes with 0.5 / 1.0 / 2.0 mm clearance; the text also
    calls the 17 mm peg "medium", we follow the size list). Select a clearance with
    scene.hole.clearance_mm. Shaft height, head height, mass (PLA print) and friction
    are chosen; the grooves on the peg''s faces are visual features for the tactile
    sensor and do not touch the hole; their width (2 mm) and depth (1.5 mm) are chosen.'
tactile_peg_l:
  name: tactile_peg_l
  paper: tactile
  role: peg L
  shape:
    type: box
    width_mm: 27.0
    depth_mm: 27.0
  height_mm: 50.0
  mass_g: 40.0
  friction: 0.5
  clearance_mm: 1.0
  other_clearances_mm:
  - 0.5
  - 2.0
  head:
    wider_by_mm: 8.0
    height_mm: 10.0
  groove:
    width_mm: 2.0
    depth_mm: 1.5
  simulated_clearance_mm: null
  notes: 'Square peg L of the tactile paper (Sec. V-A: sizes {17, 22, 27} mm for {S,
    M, L}, head 8 mm larger, holes with 0.5 / 1.0 / 2.0 mm clearance; the text also
    calls the 17 mm peg "medium", we follow the size list). Select a clearance with
    scene.hole.clearance_mm. Shaft height, head height, mass (PLA print) and friction
    are chosen; the grooves on the peg''s faces are visual features for the tactile
    sensor and do not touch the hole; their width (2 mm) and depth (1.5 mm) are chosen.'
