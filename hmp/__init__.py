"""hmp: motion-primitive hierarchical RL at a SUMO intersection (He et al., ITSC 2022)."""

__version__ = "0.1.0"
