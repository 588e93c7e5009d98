"""Run the one-joint test bench: the Multi-Loop loops on one R2 joint's stand.

Writes DIR/joint_bench.json, a PNG per test and DIR/summary.json (the metrics the tests
produced, as every experiment writes them), and prints the metrics table. Exit status 1 if
a target was missed (the files are written either way).

With --excite (a series-elastic joint), runs the designed excitation instead and writes
DIR/excitation.mcap: every 5 kHz signal the drive senses, for `r2-sim identify`.
"""

from pathlib import Path

from r2_drake.commands.common import add_out_argument, add_set_argument
from r2_drake.errors import ConfigError
from r2_drake.io.summary import format_table, summary_record, write_summary
from r2_drake.joint_bench.config import DEFAULT_JOINT_BENCH_FILE, load_joint_bench_config
from r2_drake.joint_bench.excitation import run_excitation, write_excitation_log
from r2_drake.joint_bench.run import TESTS, heading, run_joint_bench, summary_metrics, write_outputs


def configure(parser) -> None:
    parser.add_argument("--joint", required=True, help="source joint name, e.g. "
                        "r2/left_leg/joint3 (series-elastic) or r2/neck/joint0 (rigid)")
    add_out_argument(parser, "joint-bench")
    parser.add_argument("--tests", default=None,
                        help=f"comma-separated subset of {','.join(TESTS)} "
                             "(default: every test that applies to the joint)")
    parser.add_argument("--config", default=str(DEFAULT_JOINT_BENCH_FILE),
                        help="joint bench config YAML (schema "
                        "r2_drake.joint_bench.config.JointBenchConfig)")
    add_set_argument(parser, "--set plant.actuation_overlay=my_drive.yaml "
                     "--set plant.sensors.seed=3")
    parser.add_argument("--excite", action="store_true",
                        help="run the identification excitation (config `excitation`) and "
                             "write DIR/excitation.mcap instead of the tests")


def run(args) -> int:
    tests = None if args.tests is None else [t for t in args.tests.split(",") if t]
    config = load_joint_bench_config(args.config, args.set)
    if args.excite:
        if args.tests is not None:
            raise ConfigError("--excite runs the excitation alone; drop --tests")
        run = run_excitation(args.joint, config=config)
        path = write_excitation_log(run, args.out)
        print(f"excitation of {args.joint}: " + ", ".join(
            f"{s.name} {s.time[-1]:.2f} s ({s.mode}, link {'locked' if s.locked else 'free'})"
            for s in run.segments))
        print(f"wrote {path}")
        return 0
    result = run_joint_bench(args.joint, config=config, tests=tests)
    paths = write_outputs(result, args.out)
    metrics = {**summary_metrics(result), "real_time_factor": result.real_time_factor}
    paths.append(write_summary(Path(args.out) / "summary.json", metrics,
                               info={"joint": args.joint, "tests": tests}))
    print(format_table(metrics, title=heading(result)))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 1 if summary_record(metrics)["passed"] is False else 0
