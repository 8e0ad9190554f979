"""The ``beancal`` command: a thin layer over the library (each command parses, calls one function, prints).

Exit codes: 0 success; 1 a failure after the input was accepted (every run failed in the engine, a method that
could not go on, an unexpected error); 2 bad input (unknown key, value out of range, unreadable file, ...).
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import traceback

from calibration.cli import calibrate, export, lab, rsm, run
from calibration.cli.common import UsageError, keys_epilog
from calibration.errors import CalibrationFailure, InputError
from calibration.log import to_stderr
from calibration.stats.blas import on_one_blas_thread
from rigs.contract import package_version

__all__ = ["build_parser", "main", "UsageError"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="beancal",
        description="Calibrate DEM contact parameters of seeds (white kidney beans) on PyBullet: "
                    "recreate bench tests in headless simulation and compare with measurements.",
        epilog=keys_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"beancal {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run.add_parsers(sub)
    calibrate_parser = sub.add_parser("calibrate", help="calibrate contact parameters against bench measurements")
    calibrate.add_parsers(sub, calibrate_parser.add_subparsers(dest="target", required=True, metavar="TARGET"))
    calibrate.add_reproduce_parser(sub)
    rsm.add_parsers(sub)
    lab.add_parsers(sub)
    export.add_parsers(sub)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM (a batch scheduler's stop, `kill`): ended like Ctrl-C, so the runs finished so far stay in the cache,
    no output file is left half-written (results go to OUT.partial until they are whole) and the same command
    resumes."""


def _terminate(signum, frame):
    raise Terminated


@on_one_blas_thread
def main(argv=None) -> int:
    """Run one command; the one place errors become exit codes (set BEANCAL_DEBUG=1 for tracebacks)."""
    args = build_parser().parse_args(argv)
    to_stderr()
    previous = signal.signal(signal.SIGTERM, _terminate) if _main_thread() else None
    try:
        return args.handler(args)
    except InputError as exc:  # UsageError included
        print(f"beancal: error: {exc}", file=sys.stderr)
        return 2
    except CalibrationFailure as exc:
        print(f"beancal: failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as stop:
        print(f"beancal: {'terminated' if isinstance(stop, Terminated) else 'interrupted'} (finished runs are in the "
              "cache; rerun to resume)", file=sys.stderr)
        return 143 if isinstance(stop, Terminated) else 130
    except BrokenPipeError:  # the reader went away (`beancal ... | head`): nothing more to say, to anyone
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python flushes stdout at exit: let that go nowhere
        return 141
    except Exception as exc:  # noqa: BLE001 -- the boundary: anything else is a failure, said in one line
        if os.environ.get("BEANCAL_DEBUG"):
            traceback.print_exc()
        print(f"beancal: failed unexpectedly: {type(exc).__name__}: {exc} (set BEANCAL_DEBUG=1 for the traceback; "
              "please report it)", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _main_thread() -> bool:
    """Signal handlers can only be set from the main thread (a test may call main from another)."""
    import threading
    return threading.current_thread() is threading.main_thread()
