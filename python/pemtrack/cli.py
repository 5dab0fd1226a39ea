"""The ``pemtrack`` command: case files in, results files, tables and figures out.

::

    pemtrack init CASE.toml                      # the paper's base case, commented
    pemtrack run CASE.toml --out DIR [--mc N]    # PEM (and Monte Carlo), results, figures, summary
    pemtrack study CASE.toml --param track.rail_pad.stiffness --values 2e7 4e7 6e7 --out DIR
    pemtrack study [CASE.toml] --paper speed|table4 --out DIR   # the paper's studies (docs/guide.md, Studies)
    pemtrack study [CASE.toml] --tracks unit_slab ballasted --out DIR   # the same run on several track kinds
    pemtrack receptance [CASE.toml] [--kind ballasted] --out DIR  # the track's receptance and static stiffness

Long runs draw a progress bar on stderr; Ctrl-C stops a run within a fraction of a second,
prints ``interrupted`` and exits with status 130. Input errors (a bad case file, an unknown
parameter) exit with status 2, failures of a run or a missing optional package with 1.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import shutil
import sys
import tempfile
import warnings
from collections.abc import Iterator, Sequence
from typing import Any

from . import __version__
from ._core import NumericalError
from .analyses import MAX_THREADS, run_monte_carlo, run_pem
from .case_file import load_case, parse_value, save_case
from .model import Case
from .plan import plan
from .report import format_comparison, format_summary, progress_bar

#: Exit status after Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130


class _Failed(Exception):
    """A step that could not be done (exit status 1) after the others went on."""


def _say(msg: str) -> None:
    print(msg, flush=True)


def _warn(msg: str) -> None:
    print(f"pemtrack: {msg}", file=sys.stderr, flush=True)


def _progress(label: str) -> Any:
    """:func:`pemtrack.report.progress_bar`, drawing the finished bar once: the core reports
    ``done == total`` more than once at the end of a march."""
    draw = progress_bar(label)
    finished = False

    def cb(done: int, total: int) -> None:
        nonlocal finished
        if done >= total:
            if finished:
                return
            finished = True
        else:
            finished = False
        draw(done, total)

    return cb


#: The integer options: (lowest, highest, highest as shown). Checked right after parsing,
#: before any work, so a bad value never costs a run.
_INTEGER_OPTIONS = {
    "threads": (1, MAX_THREADS, str(MAX_THREADS)),
    "mc": (1, 10**7, "10000000"),
    "seed": (0, 2**64 - 1, "2**64-1"),
}


def _check_arguments(args: argparse.Namespace) -> None:
    """Converts and checks every integer option; ``ValueError`` naming the option (exit 2)."""
    for name, (lo, hi, hi_text) in _INTEGER_OPTIONS.items():
        text = getattr(args, name, None)
        if text is None or isinstance(text, int):
            continue
        try:
            v = int(text, 10)
        except ValueError:
            v = None
        if v is None or not lo <= v <= hi:
            raise ValueError(f"--{name}: must be an integer in {lo}..{hi_text}, got {text!r}")
        setattr(args, name, v)


class _OutDir:
    """The output folder: refused if it exists (unless ``force``); written as a temporary
    folder beside it and renamed to ``path`` when the command succeeds, removed when it fails
    or is interrupted (an existing folder then stays as it was)."""

    def __init__(self, path: str, force: bool) -> None:
        self.path = os.path.normpath(path)
        if os.path.exists(self.path) and not force:
            raise FileExistsError(f"{path}: exists; pass --force to replace it")
        parent = os.path.dirname(os.path.abspath(self.path))
        if not os.path.isdir(parent):
            raise FileNotFoundError(f"{path}: the folder {parent} does not exist")
        self.tmp = tempfile.mkdtemp(prefix="." + os.path.basename(self.path) + ".", suffix=".partial", dir=parent)

    def __enter__(self) -> str:
        return self.tmp

    def __exit__(self, kind: Any, value: Any, tb: Any) -> None:
        if kind is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return
        if os.path.exists(self.path):
            old = self.tmp + ".old"
            os.replace(self.path, old)
            os.replace(self.tmp, self.path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(self.tmp, self.path)


def _try_optional(what: str, fn: Any, *args: Any, **kwargs: Any) -> bool:
    """Runs ``fn``; an optional package missing is reported, not fatal to the other outputs."""
    try:
        fn(*args, **kwargs)
        return True
    except ImportError as e:
        _warn(f"{what} not written: {e}")
        return False


# ----------------------------------------------------------------------------
# commands
# ----------------------------------------------------------------------------


def _cmd_init(args: argparse.Namespace) -> int:
    if os.path.exists(args.case) and not args.force:
        raise FileExistsError(f"{args.case}: exists; pass --force to overwrite it")
    save_case(Case.paper(), args.case)
    _say(f"wrote {args.case}: the paper's base case; edit it, then: pemtrack run {args.case} --out DIR")
    return 0


def _cmd_outputs(args: argparse.Namespace) -> int:
    from .plan import available_outputs
    from .results import describe_output

    specs = available_outputs(load_case(args.case))
    width = max(len(n) for n in specs)
    for name, spec in specs.items():
        _say(f"{name:<{width}}  {spec.unit:<7} {describe_output(spec)}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    if args.keep and not args.mc:
        raise ValueError("--keep: only with --mc N")
    case = load_case(args.case)
    with _OutDir(args.out, args.force) as out:
        _run_into(args, case, out)
    _say(f"results in {args.out}/")
    return 0


def _run_into(args: argparse.Namespace, case: Case, out: str) -> None:
    from . import results_io

    a = case.analysis
    outputs = args.outputs or None
    _say(
        f"pemtrack run {args.case}: {a.speed_kmh:g} km/h, {a.n_freq} frequencies "
        f"{a.f_min:g}-{a.f_max:g} Hz, dt = {a.dt:g} s, start = {a.start}, track {case.track.length:g} m"
    )
    p = plan(case, outputs)  # validated once; PEM and Monte Carlo run the same plan
    with _executor(args) as executor:
        # through a scheduler the progress counts finished tasks
        res = run_pem(p, threads=args.threads, progress=_progress("PEM"), executor=executor)
        _say(f"PEM: {len(res.frequency)} frequencies x {res.plan.n_steps} steps in {res.wall_time:.2f} s")
        summary = format_summary(res)
        _say(summary)
        assessment, text = _comfort_safety(res)
        summary += "\n\n" + text
        mc = None
        if args.mc:
            mc = run_monte_carlo(
                p,
                n_samples=args.mc,
                seed=args.seed,
                keep=args.keep or (),
                threads=args.threads,
                progress=_progress("Monte Carlo"),
                executor=executor,
            )
            _say(f"Monte Carlo: {mc.n_samples} samples in {mc.wall_time:.2f} s")
            comparison = format_comparison(res, mc)
            _say(comparison)
            summary += "\n\n" + comparison
    save_case(case, os.path.join(out, "case.toml"))
    with open(os.path.join(out, "summary.txt"), "w", encoding="utf-8") as fh:
        fh.write(summary + "\n")
    ok = _try_optional(
        "results file",
        results_io.save_result,
        res,
        os.path.join(out, "pem.nc"),
        pseudo=args.pseudo,
        assessment=assessment,
    )
    if mc is not None:
        ok &= _try_optional("results file", results_io.save_result, mc, os.path.join(out, "monte_carlo.nc"))
    if not args.no_figures:
        from . import plotting

        _say("writing figures ...")
        ok &= _try_optional("figures", plotting.run_figures, res, out, mc=mc)
    if not ok:
        raise _Failed("some outputs were not written (see above)")


def _comfort_safety(res: Any) -> tuple[list[dict[str, Any]], str]:
    """Prints the comfort and safety table of a PEM result (pemtrack.assess) and returns its
    rows and text."""
    from . import assess
    from .report import format_table

    rows = assess.comfort_safety_rows(res)
    undefined = [r["quantity"] for r in rows if not math.isfinite(r["value"])]
    if undefined:  # e.g. a response with zero SD: printed, not stored in the results file
        _say(f"comfort and safety: undefined (not stored): {', '.join(undefined)}")
        rows = [r for r in rows if math.isfinite(r["value"])]
    width = max([len("quantity"), *(len(r["quantity"]) for r in rows)])  # the longest label sets it
    text = format_table(
        [("quantity", "quantity", f"<{width}"), ("value", "value", "11.4g"), ("unit", "unit", "<5")],
        rows,
        title=["Comfort and safety over the observation window (pemtrack.assess, docs/assess.md)"],
    )
    _say(text)
    return rows, text


def _cmd_receptance(args: argparse.Namespace) -> int:
    import numpy as np

    from .receptance import site_receptances, static_stiffness
    from .tracks import TRACK_KINDS

    track = Case.paper().track if args.case is None else load_case(args.case).track
    if args.kind is not None:
        track = TRACK_KINDS[args.kind]()
    if not 0 < args.f_max <= 1e5:
        raise ValueError(f"--f-max: must be in (0, 1e5] Hz, got {args.f_max:g}")
    f = np.geomspace(min(1.0, args.f_max / 10), args.f_max, 800)
    curves = site_receptances(track, f)
    k0 = static_stiffness(track, curves[0].x)
    with _OutDir(args.out, args.force) as out:
        lines = [f"receptance of the rail, {type(track).__name__} ({track.kind}), {f[0]:g}-{f[-1]:g} Hz"]
        lines.append(f"static stiffness 1/alpha(0) at x = {curves[0].x:g} m: {k0:.4g} N/m")
        for r in curves:
            peaks = ", ".join(f"{p:.1f}" for p in r.peaks()) or "none"
            lines.append(f"{r.label} (x = {r.x:g} m): |alpha| peaks at {peaks} Hz")
        text = "\n".join(lines)
        _say(text)
        with open(os.path.join(out, "receptance.txt"), "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
        with open(os.path.join(out, "receptance.csv"), "w", encoding="utf-8") as fh:
            fh.write("frequency_Hz," + ",".join(f"re_{i},im_{i}" for i in range(len(curves))) + "\n")
            fh.write(
                "# columns: " + "; ".join(f"{i}: {r.label} x = {r.x:g} m [m/N]" for i, r in enumerate(curves)) + "\n"
            )
            for k, fk in enumerate(f):
                parts = [repr(float(fk))] + [f"{float(r.value[k].real)!r},{float(r.value[k].imag)!r}" for r in curves]
                fh.write(",".join(parts) + "\n")
        if not args.no_figures:
            from . import plotting

            if not _try_optional(
                "figures", plotting.receptance_figure, curves, k0, os.path.join(out, "receptance.png")
            ):
                raise _Failed("some outputs were not written (see above)")
    _say(f"results in {args.out}/")
    return 0


@contextlib.contextmanager
def _executor(args: argparse.Namespace) -> Iterator[Any]:
    """The executor of ``--scheduler ADDRESS`` (a Dask client's, closed afterwards), or ``None``."""
    if not args.scheduler:
        yield None
        return
    try:
        from distributed import Client
    except ImportError as e:
        raise ImportError("--scheduler needs dask.distributed: pip install 'pemtrack[distributed]'") from e
    client = Client(args.scheduler)  # type: ignore[no-untyped-call,unused-ignore]
    try:
        yield client.get_executor()  # type: ignore[no-untyped-call,unused-ignore]
    finally:
        client.close()  # type: ignore[no-untyped-call,unused-ignore]


def _write_study(table: Any, out: str, no_figures: bool) -> bool:
    stem = os.path.join(out, "study_" + table.parameter.replace(".", "_"))
    text = table.to_text()
    _say(text)
    with open(stem + ".txt", "w", encoding="utf-8") as fh:
        fh.write(text + "\n")
    table.to_csv(stem + ".csv")
    if no_figures:
        return True
    from . import plotting

    ok = _try_optional("figures", plotting.study_figure, table, stem + "_max_psd.png")
    return ok and _try_optional("figures", plotting.study_figure, table, stem + "_mean_sd.png", key="mean_sd")


def _cmd_study(args: argparse.Namespace) -> int:
    from .study import PAPER_STUDIES

    if args.tracks is not None:
        if args.param is not None or args.paper is not None:
            raise ValueError("--tracks: not with --param or --paper")
        return _study_tracks(args)
    if (args.paper is None) == (args.param is None):
        raise ValueError("study: give either --param PATH --values ..., --paper NAME or --tracks KIND ...")
    if args.param is not None and not args.values:
        raise ValueError("--values: give at least one value for --param")
    if args.param is None and args.values:
        raise ValueError("--values: only with --param")
    if args.case is None and args.paper is None:
        raise ValueError("CASE: a case file is needed with --param")
    case = Case.paper() if args.case is None else load_case(args.case)
    runs = (
        PAPER_STUDIES[args.paper]
        if args.paper is not None
        else ((args.param, tuple(parse_value(args.param, v, case) for v in args.values)),)
    )
    with _OutDir(args.out, args.force) as out:
        _study_into(args, case, runs, out)
    _say(f"results in {args.out}/")
    return 0


def _study_tracks(args: argparse.Namespace) -> int:
    from .study import study_tracks
    from .tracks import TRACK_KINDS

    case = Case.paper() if args.case is None else load_case(args.case)
    tracks = [TRACK_KINDS[k]() for k in args.tracks]
    with _OutDir(args.out, args.force) as out:
        with _executor(args) as executor:
            _say(f"the same run on {len(tracks)} tracks: {', '.join(args.tracks)}")
            table = study_tracks(case, tracks, executor=executor, threads=args.threads, progress=_progress("tracks"))
        stem = os.path.join(out, "tracks")
        text = table.to_text()
        _say(text)
        with open(stem + ".txt", "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
        table.to_csv(stem + ".csv")
        if not args.no_figures:
            from . import plotting

            if not _try_optional("figures", plotting.track_comparison_figure, table, stem + ".png"):
                raise _Failed("some outputs were not written (see above)")
    _say(f"results in {args.out}/")
    return 0


def _study_into(args: argparse.Namespace, case: Case, runs: Any, out: str) -> None:
    from .study import study

    ok = True
    with _executor(args) as executor:
        for path, values in runs:
            shown = ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)
            _say(f"study of {path}: {shown}")
            table = study(
                case,
                path,
                values,
                executor=executor,
                outputs=args.outputs or None,
                threads=args.threads,
                progress=_progress(path),
            )
            ok &= _write_study(table, out, args.no_figures)
    if not ok:
        raise _Failed("some outputs were not written (see above)")


# ----------------------------------------------------------------------------
# the parser
# ----------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="pemtrack",
        description="Non-stationary random vibration of a train on a slab track by the pseudo excitation method (PEM).",
        epilog="Ctrl-C stops a run (exit status 130).",
    )
    ap.add_argument("--version", action="version", version=f"pemtrack {__version__}")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    ap.set_defaults(func=lambda args: _help(ap))

    p = sub.add_parser("init", help="write the paper's base case as a commented case file")
    p.add_argument("case", metavar="CASE.toml")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=_cmd_init)

    p = sub.add_parser("outputs", help="list the outputs a case offers, with their units")
    p.add_argument("case", metavar="CASE.toml")
    p.set_defaults(func=_cmd_outputs)

    def scheduler(p: argparse.ArgumentParser, what: str) -> None:
        p.add_argument(
            "--scheduler", metavar="ADDRESS", help=f"run {what} on a Dask distributed scheduler (e.g. tcp://host:8786)"
        )

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--out", required=True, metavar="DIR", help="folder for results and figures (created)")
        p.add_argument(
            "--threads",
            default=None,
            metavar="T",
            help=f"worker threads of each run, 1..{MAX_THREADS} (default: all cores)",
        )
        p.add_argument(
            "--outputs",
            nargs="+",
            default=None,
            metavar="NAME",
            help="outputs to compute (default: pemtrack.DEFAULT_OUTPUTS)",
        )
        p.add_argument("--no-figures", action="store_true", help="skip the figures")
        p.add_argument("--force", action="store_true", help="replace an existing output folder")

    p = sub.add_parser("run", help="PEM (and Monte Carlo): results file, figures, summary table")
    p.add_argument("case", metavar="CASE.toml")
    common(p)
    p.add_argument("--mc", default=None, metavar="N", help="also run Monte Carlo with N samples, 1..10000000")
    p.add_argument(
        "--keep", nargs="+", default=None, metavar="NAME", help="with --mc: keep the sample histories of these outputs"
    )
    p.add_argument(
        "--pseudo", action="store_true", help="also store the complex pseudo response in pem.nc (about 7x larger)"
    )
    p.add_argument("--seed", default=0, help="Monte Carlo seed, 0..2**64-1 (default 0)")
    scheduler(p, "the frequency and sample blocks")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("study", help="a parameter study: max PSD, its frequency and the mean SD per value")
    p.add_argument(
        "case",
        metavar="CASE.toml",
        nargs="?",
        default=None,
        help="the base case (optional with --paper: the paper's base case)",
    )
    common(p)
    p.add_argument("--param", metavar="PATH", help="dotted parameter path, e.g. track.rail_pad.stiffness")
    p.add_argument("--values", nargs="+", metavar="V", help="values of the parameter, in its unit")
    # negative values in any notation (-4e7, -.5) are values, not options
    p._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
    p.add_argument(
        "--paper",
        choices=("speed", "table4"),
        help="the paper's studies: speed 200-350 km/h, or the pad/CAM/FSL cases of Table 4",
    )
    p.add_argument(
        "--tracks",
        nargs="+",
        choices=tuple(_track_kinds()),
        metavar="KIND",
        help=f"the same run on each of these track kinds, with their defaults ({', '.join(_track_kinds())})",
    )
    scheduler(p, "the cases")
    p.set_defaults(func=_cmd_study)

    p = sub.add_parser("receptance", help="the track's point receptance over a support and mid-span, static stiffness")
    p.add_argument("case", metavar="CASE.toml", nargs="?", default=None, help="take the track from this case file")
    p.add_argument("--kind", choices=tuple(_track_kinds()), help="a track kind with its defaults instead")
    p.add_argument("--f-max", type=float, default=2000.0, metavar="HZ", help="highest frequency (default 2000 Hz)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the table and the figure (created)")
    p.add_argument("--no-figures", action="store_true", help="skip the figure")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.set_defaults(func=_cmd_receptance)
    return ap


def _track_kinds() -> dict[str, type]:
    from .tracks import TRACK_KINDS

    return TRACK_KINDS


def _help(ap: argparse.ArgumentParser) -> int:
    ap.print_help()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command line ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    args = _parser().parse_args(None if argv is None else list(argv))
    try:
        _check_arguments(args)
        with warnings.catch_warnings():
            # a doubtful setting is worth one line, not a traceback-like block per run
            warnings.simplefilter("once")
            warnings.showwarning = _show_warning
            return int(args.func(args))
    except KeyboardInterrupt:
        if sys.stderr.isatty():
            sys.stderr.write("\n")  # leave the progress bar's line
        print("interrupted", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    except (ValueError, TypeError, OSError) as e:
        if args.debug:
            raise
        _warn(f"error: {e}")
        return 2
    except (_Failed, ImportError, MemoryError, NumericalError) as e:
        if args.debug:
            raise
        _warn(f"error: {e}")
        return 1


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    _warn(f"warning: {message}")


if __name__ == "__main__":
    sys.exit(main())
