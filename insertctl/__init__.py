"""insertctl: declarative experiment runner for contact-rich insertion in pybullet."""

__version__ = "0.1.0"
