"""ConfigError: the project's own refusal of a value a user gave (a YAML field, a `--set`, a
command-line option, an input command). The command line reports it in one line and exits 2;
any other exception is a bug and keeps its traceback."""


class ConfigError(ValueError):
    """A refused value; the message names the field (and the file, where one is known)."""


def within(prefix: str, check) -> None:
    """Run `check()`; a ValueError from it is raised again as a ConfigError with `prefix.`
    before the field it names, so a section's check reports the path a user writes
    (`world.handrails[2]`)."""
    try:
        check()
    except ValueError as error:
        raise ConfigError(f"{prefix}.{error}") from error
