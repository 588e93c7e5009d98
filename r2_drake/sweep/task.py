"""One run of a sweep as the client sends it to a worker. Kept free of Drake and of the
project's configs: a Dask worker imports this module (and `worker`) to unpickle its task, and
it only starts the run's own process, so importing pydrake there would only delay it."""

import dataclasses

CONFIG_NAME = "config.yaml"  # each run's config, in its directory


@dataclasses.dataclass(frozen=True)
class RunTask:
    run_id: str
    index: int  # in the plan: the row order of the results
    values: dict  # swept path -> value, plus "sample" (k) when the spec has random samples
    experiment: str
    argv: list[str]  # the experiment's arguments but --config and --out
    config_text: str  # the run's config YAML
    timeout: float  # s, 0: none
