"""Where the project's data files live: the robot and world models and the diagram configs.

Both are inside the package, as `importlib.resources` finds them: in a source checkout
`r2_drake/models` and `r2_drake/diagrams` are links to the repository's top-level `models/`
and `diagrams/`, and a wheel carries copies (pyproject.toml's package data).
"""

from importlib import resources
from pathlib import Path

MODELS_DIR = Path(str(resources.files("r2_drake") / "models"))
DIAGRAMS_DIR = Path(str(resources.files("r2_drake") / "diagrams"))
