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
gum_box:
  name: gum_box
  paper: compliant-hand
  role: test
  shape:
    type: box
    width_mm: 40.5
    depth_mm: 20.5
  height_mm: 50.0
  mass_g: 30.0
  friction: 0.4
  clearance_mm: 1.0
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: Novel test object, Table IV clearance ~1.0 mm. The paper fits test objects
    into the training holes; the size is chosen so that the cuboid's hole (41.5 x
    21.5 mm) leaves 1.0 mm. Height, mass and friction (cardboard/plastic) are chosen.
wire_roll:
  name: wire_roll
  paper: compliant-hand
  role: test
  shape:
    type: tube
    outer_diameter_mm: 31.25
    inner_diameter_mm: 12.0
  height_mm: 40.0
  mass_g: 80.0
  friction: 0.4
  clearance_mm: 0.25
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: Novel test object, Table IV clearance ~0.25 mm; outer diameter chosen to
    leave 0.25 mm in the cylinder's 31.5 mm hole. The bore never touches the board,
    so collision uses the outer wall; mass stands for the wire. Bore, height, mass
    and friction are chosen.
hollow_box:
  name: hollow_box
  paper: compliant-hand
  role: test
  shape:
    type: box
    width_mm: 30.0
    depth_mm: 30.0
  height_mm: 45.0
  mass_g: 20.0
  friction: 0.45
  clearance_mm: 1.5
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: 'Novel test object, Table IV clearance ~1.5 mm (fits the square prism''s
    hole). Hollow: only its outer walls touch the hole, so collision is the outer
    box and the low mass stands for the empty inside. Height, mass and friction are
    chosen.'
star_prism:
  name: star_prism
  paper: compliant-hand
  role: test
  shape:
    type: star
    n_points: 5
    outer_diameter_mm: 40.0
    inner_diameter_mm: 22.0
  height_mm: 40.0
  mass_g: 30.0
  friction: 0.5
  clearance_mm: 2.5
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: 'Novel test object, Table IV clearance ~2.5 mm. Five points, diameters, height,
    mass and friction are chosen. Non-convex: object and board are convex decompositions.'
flower_prism:
  name: flower_prism
  paper: compliant-hand
  role: test
  shape:
    type: flower
    n_petals: 5
    outer_diameter_mm: 40.0
    petal_depth_mm: 7.0
  height_mm: 30.0
  mass_g: 25.0
  friction: 0.5
  clearance_mm: 0.5
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: 'Novel test object from a shape-sorting toy, Table IV clearance ~0.5 mm.
    Petal count and size, height, mass and friction are chosen. Non-convex: convex
    decompositions.'
