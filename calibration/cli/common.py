"""What every command shares: the error types, the run options, the key listing, JSON output.

Every command module parses its arguments inside ``input_errors()`` (any ValueError there is the user's input:
exit 2 with the message), then calls one library function outside it, then prints. What goes wrong after the
input was accepted is not dressed as bad input: main() reports it as a failure, exit 1.
"""
from __future__ import annotations

import argparse
import tempfile
from contextlib import contextmanager
from pathlib import Path

from calibration.data.jsonio import dumps
from calibration.data.limits import MAX_REPEATS
from calibration.errors import InputError
from calibration.run.runner import CACHE_HELP, Runner, default_cache_dir
from rigs import RIGS


class UsageError(InputError):
    """Bad input from the user: printed as one line and exit code 2."""


@contextmanager
def input_errors(prefix: str = ""):
    """Treat every ValueError raised inside as bad input (UsageError), optionally prefixed with the option."""
    try:
        yield
    except UsageError:
        raise
    except ValueError as exc:
        raise UsageError(f"{prefix}{exc}") from None


def keys_epilog() -> str:
    from calibration.data.setups import key_help
    lines = ["keys for --set (dotted; defaults from the embedded paper data):"]
    for rig_name in sorted(RIGS):
        lines.append(f"  rig {rig_name}:")
        for key, text in key_help(rig_name).items():
            lines.append(f"    {key:34s} {text}")
    lines.append("observables (what each run gives; a measurement CSV may give those marked *):")
    for rig_name in sorted(RIGS):
        cls = RIGS[rig_name]
        lines.append(f"  rig {rig_name}:")
        for obs in cls.observables:
            mark = "*" if obs in cls.measured_observables() else " "
            lines.append(f"   {mark}{obs:34s} {cls.observable_help.get(obs, '')}".rstrip())
    return "\n".join(lines)


def add_run_options(parser: argparse.ArgumentParser, *, jobs_default_text: str = "all cores") -> None:
    """--jobs, --scheduler, --cache and --no-progress: where and how a command's runs happen (every command that
    simulates takes them, with the same meaning)."""
    parser.add_argument("--jobs", type=int, default=None,
                        help=f"worker processes for the runs (default: {jobs_default_text})")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="send the runs to a dask.distributed cluster instead of local workers")
    parser.add_argument("--cache", default=None, metavar="DIR", help=CACHE_HELP)
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def add_json_option(parser: argparse.ArgumentParser, what: str = "the result") -> None:
    parser.add_argument("--json", action="store_true", help=f"print {what} as JSON")


IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def output_dir(path, option: str) -> Path:
    """A folder a command will write into, created and probed with a temporary file now: a command that cannot
    write its results says so before it computes anything (bad input, exit 2)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"{option} {str(p)!r}: is a file, not a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=p, prefix=".beancal-probe-"):
            pass
    except OSError as exc:
        raise UsageError(f"{option} {str(p)!r}: cannot write there ({exc.strerror or exc})") from None
    return p


def output_file(path, option: str, suffixes: tuple[str, ...]) -> Path:
    """A file a command will write, checked now: its kind by suffix, and a folder it can be written into."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise UsageError(f"{option} {str(p)!r}: must end in {' or '.join(suffixes)}")
    if p.is_dir():
        raise UsageError(f"{option} {str(p)!r}: is a folder, not a file")
    output_dir(p.parent, option)
    return p


def runner_from(args, *, default_jobs: int | None = None) -> Runner:
    """The Runner the run options describe; a bad --jobs or an unwritable --cache is bad input."""
    jobs = args.jobs if args.jobs is not None else default_jobs
    if jobs is not None and jobs < 1:
        raise UsageError(f"--jobs = {jobs}: must be >= 1")
    cache = output_dir(args.cache or default_cache_dir(), "--cache")
    with input_errors("--"):
        return Runner(cache, jobs=jobs, scheduler=args.scheduler, progress=not args.no_progress)


EFFECT_MODULE_HELP = ("load user-defined effects from a Python file (repeatable). The file is code: importing it runs it "
                      "with your rights, even for `beancal effects`; load only files you trust")


def check_positive(option: str, value: int, minimum: int = 1, maximum: int | None = None) -> None:
    """``value`` within [minimum, maximum] (UsageError naming the option otherwise)."""
    if value < minimum or (maximum is not None and value > maximum):
        allowed = f">= {minimum}" if maximum is None else f"an integer in {minimum}-{maximum}"
        raise UsageError(f"{option} = {value}: must be {allowed}")


def check_repeats(value: int, minimum: int = 1) -> None:
    """--repeats within [minimum, MAX_REPEATS]: more seeds than that is a mistake, not a run to start."""
    check_positive("--repeats", value, minimum, MAX_REPEATS)


def print_json(obj) -> None:
    print(dumps(obj))
