steel_peg:
  name: steel_peg
  paper: collaborative
  role: steel pair
  shape:
    type: cylinder
    diameter_mm: 15.94
  height_mm: 100.0
  mass_g: 157.0
  friction: 0.35
  clearance_mm: 0.04
  other_clearances_mm: []
  head: null
  groove: null
  simulated_clearance_mm: null
  notes: 'Steel peg 15.94 mm in a steel hole 15.98 mm (Sec. V): 0.04 mm total clearance,
    0.02 mm per side. Length chosen (100 mm); mass from steel density; friction of
    dry steel on steel, chosen lower than the wooden pair''s as the paper reports
    the two pairs'' friction differ markedly.'
