"""Paper values printed beside simulated ones. Never used to fit or tune anything.

compliant-hand paper, Table III (insertion over 30 real episodes per training object).
"""

COMPLIANT_HAND_TABLE_III = {
    # object name -> controller -> (success %, mean glances)
    "cylinder": {"random": (16, 7.1), "dfc": (83, 4.7)},
    "hex_prism": {"random": (20, 5.3), "dfc": (73, 5.0)},
    "elliptical_cylinder": {"random": (13, 7.9), "dfc": (47, 4.5)},
    "square_prism": {"random": (10, 5.7), "dfc": (53, 6.3)},
    "cuboid": {"random": (3, 6.4), "dfc": (50, 5.2)},
}

REFERENCES = {
    "compliant_hand_table_iii": ("compliant-hand paper, Table III", COMPLIANT_HAND_TABLE_III)
}
