"""Shared rules of every ``cpm3prc`` subcommand (see ``docs/errors.md``).

One place for: the parser class, whole and real number types, seeds, the design
options (``--design`` / ``--design-file FILE --run K``), output paths (checked before
the work, written atomically, saved beside the target if the write fails anyway),
repeated-option refusal, ``--json`` errors, exit codes, Ctrl-C and progress bars.

A subcommand is a module ``cpm3prc/cli/NAME.py`` with::

    def configure_parser(subparsers) -> argparse.ArgumentParser:
        p = add_command(subparsers, "NAME", run, help="...", description="...")
        p.add_argument("--samples", type=whole(minimum=1), default=1000, help="...")
        return p

    def run(args) -> int:      # 0 ok, 3 infeasible/invalid answer
        ...                    # raise UsageError(message, field="samples") for bad input

Exit codes: :data:`EXIT_CODES`, the one statement of them (the parser's help prints
:func:`exit_codes_text`; the tests hold docs/errors.md and the README to it).
"""

from __future__ import annotations

import argparse
import contextlib
import contextvars
import decimal
import json
import math
import os
import re
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

from .._text import printable as text

__all__ = [
    "EXIT_OK", "EXIT_WRITE", "EXIT_USAGE", "EXIT_INVALID", "EXIT_INTERRUPTED", "EXIT_CODES", "exit_codes_text",
    "CLIParser", "UsageError", "InvalidAnswer", "add_command", "whole", "real", "seed_type",
    "add_design_arguments", "load_design", "load_problem", "design_file", "require_positive", "add_output_argument", "check_output_path",
    "write_output", "interrupt_once", "parse_assignments", "progress", "announce", "emit_json",
]

EXIT_OK = 0
EXIT_WRITE = 1  #: the results were computed but could not be written where asked (saved elsewhere)
EXIT_USAGE = 2
EXIT_INVALID = 3
EXIT_INTERRUPTED = 130  #: Ctrl-C

#: Every exit code of ``cpm3prc`` and what it means, in short.
EXIT_CODES: dict[int, str] = {
    EXIT_OK: "ok",
    EXIT_WRITE: "output not written (saved elsewhere)",
    EXIT_USAGE: "bad input",
    EXIT_INVALID: "infeasible or invalid answer",
    EXIT_INTERRUPTED: "interrupted",
}


def exit_codes_text() -> str:
    """:data:`EXIT_CODES` as one line: ``"0 ok, 1 output not written (saved elsewhere), ..."``."""
    return ", ".join(f"{code} {meaning}" for code, meaning in EXIT_CODES.items())


# The output paths claimed so far by the command running (option -> resolved path), so that
# one path given to two options is refused before the work.
_CLAIMED: contextvars.ContextVar[dict | None] = contextvars.ContextVar("cpm3prc_claimed_outputs", default=None)

# The input files of the command running (option, path as given): no output may be one of them.
_INPUTS: contextvars.ContextVar[tuple[tuple[str, str], ...]] = contextvars.ContextVar("cpm3prc_inputs", default=())


def _input_paths(args: argparse.Namespace) -> tuple[tuple[str, str], ...]:
    """The files a command reads: ``--design-file`` (the shared design options, or report's
    repeatable sources ``[kind, path, run, fe]``) and report's ``--fe``."""
    found = []
    if isinstance(getattr(args, "design_file", None), str):
        found.append(("--design-file", args.design_file))
    for kind, value, _run, fe_path in getattr(args, "sources", None) or ():
        if kind != "preset":
            found.append(("--design-file", value))
        if fe_path is not None:
            found.append(("--fe", fe_path))
    return tuple(found)


# --json given on the command line being parsed (argparse errors happen before the
# namespace exists, so main() records it here).
_JSON_MODE: contextvars.ContextVar[bool] = contextvars.ContextVar("cpm3prc_json_mode", default=False)


class UsageError(Exception):
    """Bad command-line input: exit 2 with ``message``; ``field`` names the option (no dashes)."""

    code = EXIT_USAGE

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.message, self.field = message, field


class InvalidAnswer(UsageError):
    """The answer is infeasible or invalid: exit 3 (the partial output is already printed)."""

    code = EXIT_INVALID


# --- errors ---------------------------------------------------------------------------


def _error_json(type_: str, message: str, field: str | None) -> str:
    return json.dumps({"error": {"type": type_, "message": message, "field": field}}, indent=2)


def report_error(prog: str, type_: str, message: str, field: str | None, *, json_mode: bool,
                 usage: str | None = None) -> None:
    """Print an error: one line on stderr (after the usage for argparse errors) and,
    under ``--json``, ``{"error": {"type", "message", "field"}}`` on stdout."""
    if usage:
        sys.stderr.write(usage)
    print(f"{prog}: error: {message}", file=sys.stderr)
    if json_mode:
        print(_error_json(type_, message, field))
    sys.stdout.flush()


def _field_of(message: str) -> str | None:
    m = re.search(r"argument (--?[A-Za-z][\w-]*)", message) or re.search(
        r"arguments are required: (--?[A-Za-z][\w-]*)", message) or re.match(r"(--[A-Za-z][\w-]*)", message)
    return m.group(1).lstrip("-").replace("-", "_") if m else None


class CLIParser(argparse.ArgumentParser):
    """ArgumentParser whose errors follow docs/errors.md (JSON under --json, exit 2)
    and whose single-valued options refuse to be given twice."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("allow_abbrev", False)  # --s must not silently mean --seed
        super().__init__(*args, **kwargs)
        _register_once_actions(self)

    def error(self, message: str):  # noqa: D102  (argparse API)
        message = re.sub(r"^argument (--?[\w-]+)(/--?[\w-]+)*: ", r"\1: ", message)
        report_error(self.prog, "UsageError", message, _field_of(message),
                     json_mode=_JSON_MODE.get(), usage=self.format_usage())
        raise SystemExit(EXIT_USAGE)


class _Once:
    """Mixin of argparse actions: the option may be given once."""

    def __call__(self, parser, namespace, values, option_string=None):
        seen = namespace.__dict__.setdefault("_given_once", set())
        if self.dest in seen:
            parser.error(f"{option_string or self.dest} is given twice; give it once")
        seen.add(self.dest)
        super().__call__(parser, namespace, values, option_string)


class _StoreOnce(_Once, argparse._StoreAction):
    pass


class _StoreTrueOnce(_Once, argparse._StoreTrueAction):
    pass


class _StoreFalseOnce(_Once, argparse._StoreFalseAction):
    pass


class _StoreConstOnce(_Once, argparse._StoreConstAction):
    pass


def _register_once_actions(parser: argparse.ArgumentParser) -> None:
    for name, cls in ((None, _StoreOnce), ("store", _StoreOnce), ("store_true", _StoreTrueOnce),
                      ("store_false", _StoreFalseOnce), ("store_const", _StoreConstOnce)):
        parser.register("action", name, cls)


def add_command(subparsers, name: str, run: Callable[[argparse.Namespace], int], *, help: str,
                description: str | None = None, json_help: str = "print the result as JSON (errors too)",
                progress: bool = False, **kwargs) -> argparse.ArgumentParser:
    """Create the parser of subcommand ``name``: ``--json`` (and ``--quiet`` with
    ``progress=True``) are added, repeated options refused, and ``args.func`` set to
    ``run`` wrapped by :func:`guarded` (errors, exit codes, Ctrl-C)."""
    p = subparsers.add_parser(name, help=help, description=description or help, **kwargs)
    _register_once_actions(p)  # also when the caller's parser is a plain ArgumentParser
    p.add_argument("--json", action="store_true", help=json_help)
    if progress:
        p.add_argument("--quiet", action="store_true", help="no progress bar (none is shown when stderr is not a terminal)")
    p.set_defaults(func=guarded(run, p), parser=p, command=name)
    return p


def guarded(run: Callable[[argparse.Namespace], int], parser: argparse.ArgumentParser):
    """``run`` with the CLI's error rules: UsageError and the library's CPMValueError
    exit 2 (3 for :class:`InvalidAnswer` and a solve's ConvergenceError), Ctrl-C exits 130 with one line (only the first
    Ctrl-C interrupts: :func:`interrupt_once`), a broken pipe exits quietly.  Errors go to
    stderr and, under --json, as JSON to stdout."""

    def call(args: argparse.Namespace) -> int:
        from ..errors import ConvergenceError, CPMValueError

        json_mode = bool(getattr(args, "json", False))
        claimed = _CLAIMED.set({})  # the output paths of this command (check_output_path)
        inputs = _INPUTS.set(_input_paths(args))  # and the files it reads, never overwritten
        try:
            with interrupt_once():  # a second Ctrl-C must not lose what the first one saved
                return int(run(args))
        except UsageError as exc:
            report_error(parser.prog, type(exc).__name__, exc.message, exc.field, json_mode=json_mode)
            raise SystemExit(exc.code) from None
        except CPMValueError as exc:
            report_error(parser.prog, type(exc).__name__, str(exc), getattr(exc, "field", None),
                         json_mode=json_mode)
            raise SystemExit(EXIT_USAGE) from None
        except ConvergenceError as exc:  # a solve that did not converge: no valid answer, not bad input
            report_error(parser.prog, type(exc).__name__, str(exc), None, json_mode=json_mode)
            raise SystemExit(EXIT_INVALID) from None
        except KeyboardInterrupt:
            report_error(parser.prog, "Interrupted", "interrupted (Ctrl-C); no result to show",
                         None, json_mode=json_mode)
            raise SystemExit(EXIT_INTERRUPTED) from None
        finally:
            _CLAIMED.reset(claimed)
            _INPUTS.reset(inputs)

    call.__wrapped__ = run  # type: ignore[attr-defined]
    return call


def _non_finite(obj, path="") -> list[str]:
    if isinstance(obj, dict):
        return [p for k, v in obj.items() for p in _non_finite(v, f"{path}.{k}" if path else str(k))]
    if isinstance(obj, (list, tuple)):
        return [p for i, v in enumerate(obj) for p in _non_finite(v, f"{path}[{i}]")]
    if isinstance(obj, float) and not math.isfinite(obj):
        return [path or "(value)"]
    return []


def emit_json(data: Any) -> None:
    """Print ``data`` as strict JSON.  A NaN or infinity would not be JSON, and a result must
    be finite: raise :class:`InvalidAnswer` (exit 3) naming where, before printing anything."""
    bad = _non_finite(data)
    if bad:
        raise InvalidAnswer(f"the result is not finite at {', '.join(bad[:5])}"
                            + (f" and {len(bad) - 5} more" if len(bad) > 5 else "")
                            + ": these inputs are outside what the model can evaluate")
    print(json.dumps(data, indent=2, allow_nan=False))


# --- numbers --------------------------------------------------------------------------


def whole(minimum: int | None = None, maximum: int | None = None):
    """argparse type: a whole number in [minimum, maximum].  ``1e6`` and ``1_000`` are
    accepted when they are whole; ``1.5``, ``nan``, ``inf``, ``true`` are refused."""

    def parse(text: str) -> int:
        s = text.strip().replace("_", "")
        try:
            d = decimal.Decimal(s)
        except decimal.InvalidOperation:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if not d.is_finite() or d != d.to_integral_value():
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number")
        if abs(d.adjusted()) > 30:
            hi = f"{_range(minimum, maximum)}" if maximum is not None else f"{_range(minimum, None)} and below 1e30"
            raise argparse.ArgumentTypeError(f"{text!r} is too large: allowed range is {hi}")
        value = int(d)
        if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
            raise argparse.ArgumentTypeError(f"{value} is invalid: allowed range is {_range(minimum, maximum)}")
        return value

    parse.__name__ = "whole number"
    return parse


def _range(lo, hi, unit: str = "") -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f"{lo:g}{u} to {hi:g}{u}" if isinstance(lo, float) or isinstance(hi, float) else f"{lo} to {hi}"
    if lo is not None:
        return f">= {lo}{u}"
    if hi is not None:
        return f"<= {hi}{u}"
    return "any whole number"


#: Largest magnitude a real option accepts unless it says otherwise: beyond it the
#: models' products overflow double precision (1e308).
REAL_LIMIT = 1e12


def real(minimum: float | None = None, maximum: float | None = None, *, unit: str = "",
         exclusive: bool = True, limit: float = REAL_LIMIT):
    """argparse type: a finite real number; refused: nan, inf, |x| > ``limit`` and values
    outside (minimum, maximum) (open interval unless ``exclusive=False``)."""

    def parse(text: str) -> float:
        try:
            value = float(text.strip().replace("_", ""))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number{' in ' + unit if unit else ''}") from None
        u = f" {unit}" if unit else ""
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not finite: give a finite number{u}")
        if abs(value) > limit:
            raise argparse.ArgumentTypeError(f"{value:g}{u} is too large in magnitude: allowed |value| <= {limit:g}{u}")
        lo_bad = minimum is not None and (value <= minimum if exclusive else value < minimum)
        hi_bad = maximum is not None and (value >= maximum if exclusive else value > maximum)
        if lo_bad or hi_bad:
            lt = "<" if exclusive else "<="
            parts = [f"{minimum:g}{u} {lt} value" if minimum is not None else "value",
                     f" {lt} {maximum:g}{u}" if maximum is not None else ""]
            raise argparse.ArgumentTypeError(f"{value:g}{u} is invalid: allowed range is {''.join(parts)}")
        return value

    parse.__name__ = "number"
    return parse


#: argparse type of a seed: a whole number 0 .. 2**32 - 1 (what numpy's legacy seeding accepts).
seed_type = whole(0, 2**32 - 1)


def add_seed_argument(p: argparse.ArgumentParser, default: int = 0, help: str | None = None) -> None:
    p.add_argument("--seed", type=seed_type, default=default,
                   help=help or f"seed, a whole number 0 .. 2**32-1 (default {default}); same seed, same result")


# --- NAME=VALUE options (--set, --tol) ------------------------------------------------


def parse_assignments(items: list[str] | None, option: str, fields, valid: str | None = None
                      ) -> list[tuple[str, str, str]]:
    """Split ``NAME=VALUE`` items of a repeatable option into (item, name, text).

    Refused (UsageError): no ``=`` ("no value; give NAME=VALUE"), an unknown name, the
    same NAME twice; every message lists the valid fields (``valid``, default the names)."""
    valid = valid or ", ".join(fields)
    seen: dict[str, str] = {}
    out = []
    field = option.lstrip("-").replace("-", "_")
    for item in items or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            if name in fields:
                raise UsageError(f"{option} {item!r}: no value; give {option} {name}=VALUE; valid fields: {valid}",
                                 field)
            raise UsageError(f"{option} {item!r}: give NAME=VALUE; unknown field {name!r}; valid fields: {valid}", field)
        if name not in fields:
            raise UsageError(f"{option} {item!r}: unknown field {name!r}; valid fields: {valid}", field)
        if name in seen:
            raise UsageError(f"{option} {name} is given twice ({seen[name]!r} and {item!r}); give it once; "
                             f"valid fields: {valid}", field)
        seen[name] = item
        out.append((item, name, text.strip()))
    return out


# --- designs --------------------------------------------------------------------------


def add_design_arguments(p: argparse.ArgumentParser, default: str = "table2") -> None:
    """``--design table1|table2`` or ``--design-file FILE [--run K]`` (mutually exclusive)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--design", choices=("table2", "table1"), default=None,
                   help=f"nominal design: a preset of the paper (default {default})")
    g.add_argument("--design-file", metavar="FILE",
                   help="nominal design from a file written by `cpm3prc optimize --out` (see --run)")
    p.add_argument("--run", type=whole(0), default=None, metavar="K",
                   help="with --design-file: which run of the file (0-based; default: its FE-verified run, "
                        "else its robust run, else the best feasible)")
    p.set_defaults(_design_default=default)


def load_design(args: argparse.Namespace, *, needs_solid: bool = False):
    """The design selected by :func:`add_design_arguments` -> (CPMParameters, label), judged once
    (:func:`cpm3prc.design.verdict.judge`; the verdict is left in ``args.verdict``).

    A design file's design is judged by the file's own problem (its model), a preset by the
    paper's.  ``needs_solid`` (a command that builds the stage): a design that cannot be built is
    refused now (GeometryError naming why, exit 2), before any work; otherwise that is a warning.
    A design file's run that is infeasible by its own problem is a warning (a preset is the
    paper's printed design: its margins are the report's to show)."""
    from ..design.verdict import judge
    from ..presets import TABLE1, TABLE2

    path = getattr(args, "design_file", None)
    problem = None
    if path is None:
        if getattr(args, "run", None) is not None:
            raise UsageError("--run needs --design-file FILE", "run")
        name = args.design or args._design_default
        design, label = (TABLE1 if name == "table1" else TABLE2), name.upper()
    else:
        if not Path(path).is_file():
            raise UsageError(f"--design-file {text(path)!r}: no such file", "design_file")
        file = design_file(args)
        try:
            chosen = file.run(args.run)
        except (OSError, ValueError, KeyError) as exc:
            raise UsageError(f"--design-file {text(path)!r}: {text(str(exc))}", "design_file") from None
        design, problem = chosen.design, file.problem
        label = text(f"{path}") + (f" run {args.run}" if args.run is not None
                                   else f" (best run, {file.runs.index(chosen)})")
    verdict = judge(design, problem, label=label)
    args.verdict = verdict
    command = getattr(args, "command", "cpm3prc")
    if needs_solid:
        verdict.require_buildable()
    elif not verdict.buildable:
        print(f"cpm3prc {command}: warning: {verdict}", file=sys.stderr)
    if path is not None and not verdict.feasible and verdict.buildable:
        print(f"cpm3prc {command}: warning: {verdict}", file=sys.stderr)
    return design, label


def require_positive(label: str, **values) -> None:
    """Refuse (:class:`InvalidAnswer`, exit 3) an answer whose named values -- frequencies [Hz],
    stiffnesses [N/m] ... -- are not all finite and > 0, naming the design ``label``: a frequency
    of 0 or a NaN from a valid input is no result (e.g. a hinge of t = 0.1 um: the modes underflow)."""
    import numpy as np

    for name, value in values.items():
        arr = np.asarray(value, dtype=float)
        bad = ~(np.isfinite(arr) & (arr > 0))
        if bad.any():
            raise InvalidAnswer(f"{text(label)}: {name} = {arr.tolist()!r} is not finite and > 0 "
                                f"({int(bad.sum())} of {arr.size}): the model cannot give a meaningful answer "
                                "for this design (check its dimensions and units)")


def load_problem(args: argparse.Namespace):
    """The design problem (model, targets, factors) a ``--design-file`` was optimised under,
    or None for a preset ``--design`` (then the paper's problem applies)."""
    if getattr(args, "design_file", None) is None:
        return None
    return design_file(args).problem


def design_file(args: argparse.Namespace):
    """The :class:`cpm3prc.design.designfile.DesignFile` of ``--design-file``, read once per command
    (its runs are re-evaluated by its problem on reading: under the network model, a network solve
    each) and kept on ``args``; UsageError for a file that cannot be read."""
    path = args.design_file
    cached = getattr(args, "_design_file_read", None)
    if cached is not None and cached[0] == path:
        return cached[1]
    from ..design.designfile import load_design_file

    try:
        file = load_design_file(path)
    except (OSError, ValueError, KeyError) as exc:
        raise UsageError(f"--design-file {text(path)!r}: {text(str(exc))}", "design_file") from None
    args._design_file_read = (path, file)
    return file


# --- output paths ---------------------------------------------------------------------


def add_output_argument(p: argparse.ArgumentParser, flag: str = "--out", help: str = "write the result to FILE") -> None:
    p.add_argument(flag, metavar="FILE", help=help + " (atomically; checked before the work starts)")


def check_output_path(value: str | None, option: str = "--out", *, directory: bool = False) -> Path | None:
    """Refuse now (UsageError) an output path the final write would fail on.

    ``value`` None: nothing to write.  Refused: the empty string; a target that is a
    directory (or, with ``directory=True``, an existing non-directory); a parent that
    is missing, not a directory or not writable -- tested by creating and removing a
    temporary file there, the way :func:`cpm3prc._io.write_atomic` will.
    """
    if value is None:
        return None
    field = option.lstrip("-").replace("-", "_")
    if not value.strip():
        raise UsageError(f"{option} {value!r}: empty path; give a file name", field)
    path = Path(value).expanduser()
    if directory:
        if path.exists() and not path.is_dir():
            raise UsageError(f"{option} {value!r}: exists and is not a directory", field)
        probe_dir = path if path.is_dir() else path.parent
        if not path.is_dir() and not (probe_dir.resolve().is_dir()):
            raise UsageError(f"{option} {value!r}: parent directory {str(probe_dir)!r} does not exist", field)
    else:
        if path.is_dir():
            raise UsageError(f"{option} {value!r}: is a directory; give a file name", field)
        if path.exists() and not path.is_file():  # a FIFO, a device, a socket: a rename would replace it
            raise UsageError(f"{option} {value!r}: exists and is not a regular file (a FIFO, device or socket); "
                             "the atomic write would replace it: give the name of a regular file", field)
        probe_dir = path.resolve().parent
        if not probe_dir.is_dir():
            raise UsageError(f"{option} {value!r}: directory {str(probe_dir)!r} does not exist or is not writable", field)
    _claim(option, value, path, field)
    from .._io import probe_writable

    try:
        probe_writable(probe_dir, path.name or "x")
    except OSError as exc:
        raise UsageError(f"{option} {value!r}: directory {str(probe_dir)!r} does not exist or is not writable "
                         f"({exc.strerror or exc})", field) from None
    return path


def _claim(option: str, value: str, path: Path, field: str) -> None:
    """Refuse an output path that is an input file of this command (or the same file by another
    name, or a directory holding one), or already given to another option, or inside / around
    one (a DXF folder swapped in whole would take a STEP file inside it along)."""
    mine = path.resolve()
    for other, given in _INPUTS.get():
        theirs = Path(given).expanduser().resolve()
        same = mine == theirs or (mine.exists() and theirs.exists() and os.path.samefile(mine, theirs))
        if same or mine in theirs.parents:
            how = "is the same file as" if same else "is a directory holding"
            raise UsageError(f"{option} {value!r} {how} the input {other} {given!r}: the write would destroy it; "
                             "give the output another path", field)
    claimed = _CLAIMED.get()
    if claimed is None:
        return
    for other, theirs in claimed.items():
        if mine == theirs or theirs in mine.parents or mine in theirs.parents:
            how = "is the same path as" if mine == theirs else "overlaps the path of"
            raise UsageError(f"{option} {value!r} {how} {other} ({str(theirs)!r}): give each output its own path",
                             field)
    claimed[option] = mine


@contextlib.contextmanager
def interrupt_once():
    """Within: the first Ctrl-C raises KeyboardInterrupt as usual; every later one is held off, so
    that what finished is still printed and saved (two Ctrl-C's 15 ms apart lost a whole run's file).
    A no-op outside the main thread (where no signal handler can be set)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    count = [0]

    def handler(signum, frame):
        count[0] += 1
        if count[0] == 1:
            raise KeyboardInterrupt

    old = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)  # what finished is printed and saved by now


def write_output(path: Path, write: Callable[[Path], None], *, what: str = "results") -> bool:
    """Write ``path`` with ``write(path)`` (itself atomic); if that fails, save beside it
    (``NAME.saved-PID``, else in the working or temporary directory) and say where on
    stderr.  Returns True when ``path`` was written."""
    try:
        write(path)
        return True
    except OSError as exc:
        first = exc
    candidates = [path.with_name(f"{path.name}.saved-{os.getpid()}"),
                  Path.cwd() / f"{path.name}.saved-{os.getpid()}",
                  Path(tempfile.gettempdir()) / f"{path.name}.saved-{os.getpid()}"]
    for alt in candidates:
        try:
            write(alt)
        except OSError:
            continue
        print(f"cpm3prc: could not write {str(path)!r} ({first.strerror or first}); "
              f"the {what} were saved to {str(alt)!r}", file=sys.stderr)
        return False
    print(f"cpm3prc: could not write {str(path)!r} ({first.strerror or first}) nor save the {what} "
          "anywhere; they are printed above", file=sys.stderr)
    return False


# --- progress -------------------------------------------------------------------------


def progress_enabled(args: argparse.Namespace | None) -> bool:
    """Progress bars are drawn on stderr when it is a terminal and --quiet is not given."""
    if args is not None and getattr(args, "quiet", False):
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


class _NoBar:
    n = 0

    def update(self, n=1):
        self.n += n

    def set_description(self, *a, **k):
        pass

    def set_postfix(self, *a, **k):
        pass

    def set_postfix_str(self, *a, **k):
        pass

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def progress(args: argparse.Namespace | None, total: float, desc: str, unit: str = "it"):
    """An overall progress bar (tqdm: percentage, rate, ETA) on stderr, or a silent
    stand-in with the same methods (update, set_description, set_postfix_str, close)
    when stderr is not a terminal or --quiet is given.  Use as a context manager."""
    if not progress_enabled(args):
        return _NoBar()
    import shutil

    try:
        from tqdm import tqdm  # installed with pyswarms (a core dependency); degrade quietly if absent
    except ImportError:
        return _NoBar()

    size = shutil.get_terminal_size((80, 24))  # a terminal of unknown size (0 x 0) would hide the bar
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, ncols=min(size.columns or 80, 120),
                nrows=size.lines or 24, leave=False,
                bar_format="{desc}{percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} "
                           "[{elapsed}<{remaining}, {rate_fmt}{postfix}]")


def announce(args: argparse.Namespace | None, text: str) -> None:
    """State the size of a long run and its estimate on stderr (not under --quiet)."""
    if args is not None and getattr(args, "quiet", False):
        return
    print(text, file=sys.stderr)


def human_seconds(s: float) -> str:
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    if s < 172800:
        return f"{s / 3600:.1f} h"
    return f"{s / 86400:.1f} days"


@contextlib.contextmanager
def timed():
    t0 = time.perf_counter()
    box = [0.0]
    try:
        yield box
    finally:
        box[0] = time.perf_counter() - t0
