"""Line drawing (paper IV-B), the same as `r2-sim draw`.

Usage: python sims/draw.py --out DIR [--laps N] [--config FILE] [--params FILE] [--no-html]
"""

import argparse
import sys

from r2_drake.commands import draw

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=draw.__doc__)
    draw.configure(parser)
    sys.exit(draw.run(parser.parse_args()))
