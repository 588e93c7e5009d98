"""r2_drake: Robonaut 2's Multi-Loop and RoboDyn control as a Drake systems diagram."""

__version__ = "0.1.0"
