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
hex_prism:
  name: hex_prism
  paper: compliant-hand
  role: train
  shape:
    type: prism
    n_sides: 6
    across_flats_mm: 30.0
  height_mm: 60.0
  mass_g: 50.0
  friction: 0.5
  clearance_mm: 1.5
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: Training object (Sec. IV-A), clearance 1.5 mm. Size across flats, height,
    mass and friction are chosen.
elliptical_cylinder:
  name: elliptical_cylinder
  paper: compliant-hand
  role: train
  shape:
    type: ellipse
    major_mm: 40.0
    minor_mm: 24.0
  height_mm: 60.0
  mass_g: 45.0
  friction: 0.5
  clearance_mm: 1.5
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: Training object (Sec. IV-A), clearance 1.5 mm. Axes, height, mass and friction
    are chosen.
square_prism:
  name: square_prism
  paper: compliant-hand
  role: train
  shape:
    type: box
    width_mm: 30.0
    depth_mm: 30.0
  height_mm: 60.0
  mass_g: 55.0
  friction: 0.5
  clearance_mm: 1.5
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: Training object (Sec. IV-A), clearance 1.5 mm. Side, height, mass and friction
    are chosen.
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
