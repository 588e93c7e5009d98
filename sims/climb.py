"""ARGOS climbing (paper IV-A) as a script: `python sims/climb.py --out out [--steps 2]`."""

import argparse

from r2_drake.commands import climb

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=climb.__doc__.splitlines()[0])
    climb.configure(parser)
    raise SystemExit(climb.run(parser.parse_args()))
