cylinder:
  name: cylinder
  paper: compliant-hand
  role: train
  shape:
    type: cylinder
    diameter_mm: 30.0
  height_mm: 60.0
  mass_g: 40.0
  friction: 0.5
  clearance_mm: 1.5
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: 'Training object (Sec. IV-A), 3D printed, hole clearance 1.5 mm. The paper
    gives no dimensions: diameter, height, mass (PLA print) and friction are chosen.'
cuboid:
  name: cuboid
  paper: compliant-hand
  role: train
  shape:
    type: box
    width_mm: 40.0
    depth_mm: 20.0
  height_mm: 60.0
  mass_g: 50.0
  friction: 0.5
  clearance_mm: 1.5
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: Training object (Sec. IV-A), 3D printed, clearance 1.5 mm. Cross-section,
    height, mass and friction are chosen (not given in the paper).
