"""The experiments' control path knows only what R2 senses: no script class (its `run`,
`observe` and helpers) reaches the plant, the World's ground truth or a `truth_` port. What
the checker looks for is tested on examples of each; then every script module is held to it.
"""

import ast
import inspect
import textwrap
import unittest

from r2_drake.experiments import camera_frames, climb, climb_start, draw, interact

# Calls that read the simulated world as it is.
TRUTH_CALLS = {"CalcPoseInWorld", "EvalBodyPoseInWorld", "get_contact_results_output_port",
               "GetPositions", "GetPositionsAndVelocities", "get_body_poses_output_port",
               "ground_truth", "grasp_target_pose", "held"}
# What a script may do with the World: the person's tap is the world acting, not sensing.
WORLD_ACTIONS = {"tap"}


def truth_uses(source: str, kinds=(ast.ClassDef,)) -> list[str]:
    """What the classes (or other `kinds` of definition) in `source` do that reads the
    truth, one line each."""
    found = []
    for node in ast.walk(ast.parse(textwrap.dedent(source))):
        if not isinstance(node, kinds):
            continue
        for inner in ast.walk(node):
            if isinstance(inner, ast.Attribute):
                if inner.attr in TRUTH_CALLS or inner.attr == "plant" and \
                        not _named(inner.value, "config"):
                    found.append(f"line {inner.lineno}: .{inner.attr}")
                # The World handle (self.world, harness.world), not a config's or the
                # station's description of the world (its rails' names).
                if inner.attr == "world" and _named(inner.value, "self", "harness") \
                        and not _acts(inner, node):
                    found.append(f"line {inner.lineno}: .world")
            elif isinstance(inner, ast.Constant) and isinstance(inner.value, str) and \
                    inner.value.startswith("truth_"):
                found.append(f"line {inner.lineno}: {inner.value!r}")
    return found


def _named(node: ast.AST, *names: str) -> bool:
    """`node` is a name, or an attribute, called one of `names`."""
    return (isinstance(node, ast.Name) and node.id in names) or \
        (isinstance(node, ast.Attribute) and node.attr in names)


def _acts(world: ast.Attribute, tree: ast.AST) -> bool:
    """`world` (an `x.world` node) is used only as `x.world.<action>(...)` or assigned."""
    for parent in ast.walk(tree):
        if isinstance(parent, ast.Attribute) and parent.value is world:
            return parent.attr in WORLD_ACTIONS
        if isinstance(parent, ast.Assign) and world in parent.targets:
            return True
    return False


class ScriptsSenseOnlyTest(unittest.TestCase):
    def test_the_checker_finds_each_kind(self):
        for line in ("self.world.frame_pose('r2/pelvis')", "self.harness.world.held()",
                     "self.robot.read('truth_plant_state')",
                     "self.station.plant.GetFrameByName('x')",
                     "plant.get_contact_results_output_port().Eval(c)",
                     "self.world.held()"):
            with self.subTest(line=line):
                source = f"class S:\n    def run(self):\n        {line}\n"
                self.assertTrue(truth_uses(source), line)
        self.assertEqual(truth_uses("class S:\n    def run(self):\n        "
                                    "self.world.tap(1.0)\n        self.robot.read('x')\n"
                                    "        self.config.plant.camera\n"), [])

    def test_no_script_reads_the_truth(self):
        for module in (climb, draw, interact, camera_frames):
            with self.subTest(module=module.__name__):
                classes = "\n".join(inspect.getsource(cls) for _, cls in
                                    inspect.getmembers(module, inspect.isclass)
                                    if cls.__module__ == module.__name__)
                self.assertEqual(truth_uses(classes), [])
        # The climb's start is the script's too: functions of its own module.
        self.assertEqual(truth_uses(inspect.getsource(climb_start),
                                    (ast.ClassDef, ast.FunctionDef)), [])


if __name__ == "__main__":
    unittest.main()
