"""A spec as the list of its runs: every grid combination, each with the spec's seeded random
samples (the k-th sample is the same at every grid point, so points compare on equal noise).

The list depends on the spec and the base config only, never on the cluster, so results do
not depend on the number of workers. A run's id hashes what it runs (experiment, arguments,
config text, sample number): re-running an unchanged spec finds the runs it already did.
"""

import copy
import hashlib
import itertools
import json
import tempfile
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load

from r2_drake.config_paths import set_path
from r2_drake.sweep.spec import EXPERIMENTS, SweepSpec, base_config_path
from r2_drake.sweep.task import CONFIG_NAME, RunTask
from r2_drake.yaml_config import load_checked


def _samples(spec: SweepSpec) -> list[dict]:
    """The random samples in draw order: a fixed function of the seed."""
    random = spec.random
    if random.samples == 0:
        return [{}]
    rng = np.random.default_rng(random.seed)
    samples = []
    for k in range(random.samples):
        sample = {"sample": k}
        for path, (low, high) in random.uniform.items():
            sample[path] = float(rng.uniform(low, high))
        for path, (low, high) in random.integers.items():
            sample[path] = int(rng.integers(low, high, endpoint=True))
        samples.append(sample)
    return samples


def plan_runs(spec: SweepSpec, spec_file: str | Path) -> list[RunTask]:
    """Every run of the spec, each config checked (`check()` included) before any run
    starts."""
    with tempfile.TemporaryDirectory(prefix="r2_sweep_plan_") as scratch:
        return _plan(spec, spec_file, Path(scratch) / CONFIG_NAME)


def _plan(spec: SweepSpec, spec_file: str | Path, check_file: Path) -> list[RunTask]:
    base_file = base_config_path(spec, spec_file)
    base = yaml_load(filename=str(base_file)) or {}
    schema = EXPERIMENTS[spec.experiment].schema
    argv = spec.argv()
    points = [dict(zip(spec.grid, combo, strict=True))
              for combo in itertools.product(*spec.grid.values())]
    tasks = []
    for point, sample in itertools.product(points, _samples(spec)):
        values = {**point, **sample}
        document = copy.deepcopy(base)
        for path, value in values.items():
            if path != "sample":
                set_path(document, path, value)
        text = f"# {base_file.name} with {json.dumps(values)}\n" + yaml.safe_dump(
            document, sort_keys=False)
        check_file.write_text(text, encoding="utf-8")
        try:
            load_checked(schema, check_file)
        except ValueError as error:
            raise ValueError(f"{spec_file}: run {values}: {error}") from error
        identity = json.dumps([spec.experiment, argv, text, sample.get("sample")])
        run_id = hashlib.sha256(identity.encode()).hexdigest()[:12]
        tasks.append(RunTask(run_id, len(tasks), values, spec.experiment, argv, text,
                             spec.timeout))
    return tasks
