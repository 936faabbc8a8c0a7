"""The one place where recipe/table units (mm, degrees, grams) meet SI units (m, rad, kg)."""

import math

MM = 1e-3
G = 1e-3
DEG = math.pi / 180.0
GRAVITY = 9.81  # m/s², every scene's and plan's


def mm_to_m(x: float) -> float:
    return x * MM


def m_to_mm(x: float) -> float:
    return x / MM


def deg_to_rad(x: float) -> float:
    return x * DEG


def rad_to_deg(x: float) -> float:
    return x / DEG


def g_to_kg(x: float) -> float:
    return x * G
