"""Human interaction (paper IV-C), the same as `r2-sim interact`.

Usage: python sims/interact.py --out DIR [--config FILE] [--params FILE] [--no-html]
"""

import argparse
import sys

from r2_drake.commands import interact

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=interact.__doc__)
    interact.configure(parser)
    sys.exit(interact.run(parser.parse_args()))
