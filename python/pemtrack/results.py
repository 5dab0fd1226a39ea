"""Result objects that know their axes and units.

PSD convention (as scipy.signal): one-sided, so that ``σ² = ∫₀^∞ S(ω) dω``. The pseudo
excitation has amplitude ``sqrt(S_r(ω))`` with ``S_r`` per rad/s, so ``|ũ|²`` is the PSD per
rad/s; per Hz it is ``2π`` times that. The SD sums the PSD over the frequency points with the
point spacing ``Δω`` as weight, ``σ²(t) = Σ_k S(ω_k, t) Δω`` (docs/model.md, PEM).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .model import Case
from .plan import OutputSpec, RunPlan


def _per(per: object) -> float:
    """The factor from per rad/s to ``per`` ('Hz': 2π, 'rad/s': 1); anything else is refused."""
    if not isinstance(per, str) or per not in ("Hz", "rad/s"):
        raise ValueError(f"per: must be 'Hz' or 'rad/s', got {per!r}")
    return 2 * np.pi if per == "Hz" else 1.0


def _psd_unit(unit: str, per: str) -> str:
    _per(per)
    return f"({unit})²/{'Hz' if per == 'Hz' else '(rad/s)'}"


_BODIES = {"car_body": "car body", "car_body_pitch": "car body pitch"}


def describe_output(spec: OutputSpec) -> str:
    """An output in words, for titles and file attributes: ``'wheel–rail force, wheel 1'``,
    ``'car body pitch acceleration'``, ``'rail acceleration at x = 61.875 m'``."""
    name = spec.name.split("@")[0]
    if spec.kind == "contact":
        return f"wheel–rail force, wheel {spec.index + 1}"
    if spec.kind == "vehicle":
        body = name[: -len(spec.quantity) - 1]
        words = _BODIES.get(body, body.replace("_", " "))
        car = spec.name.partition("@car")[2]
        return f"{words} {spec.quantity}" + (f", car {car}" if car else "")
    name = name.removesuffix("_rate")
    what = {"pad_force": "rail pad force", "cam_force": "CAM force"}.get(name, name.replace("_", " "))
    rate = " rate" if spec.quantity == "rate" else ""
    return f"{what}{rate} at x = {spec.x:g} m"


class SummaryTable(list[dict[str, Any]]):
    """The rows of :meth:`PemResult.summary` (a list of dicts, one per output) with the
    table's views: :meth:`to_text`, :meth:`to_csv`, :meth:`to_pandas`."""

    def __init__(self, rows: list[dict[str, Any]], window: tuple[float, float]) -> None:
        super().__init__(rows)
        self.window = window

    def to_text(self) -> str:
        """Aligned text, as ``pemtrack run`` prints it."""
        from .report import SUMMARY_COLUMNS, format_table

        lo, hi = self.window
        return format_table(
            (("output", "output", "<30"), *SUMMARY_COLUMNS),
            self,
            [f"observation window: leading wheel at {lo:g} .. {hi:g} m"],
        )

    def __str__(self) -> str:
        return self.to_text()

    def to_csv(self) -> str:
        """The rows as CSV text (numbers in full precision)."""
        keys = list(self[0]) if self else ["output"]
        lines = [",".join(keys)]
        lines += [",".join(repr(r[k]) if isinstance(r[k], float) else str(r[k]) for k in keys) for r in self]
        return "\n".join(lines) + "\n"

    def to_pandas(self) -> Any:
        """The rows as a :class:`pandas.DataFrame` (pandas is optional)."""
        try:
            import pandas as pd  # type: ignore[import-untyped,unused-ignore]
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("SummaryTable.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(list(self))


@dataclass(frozen=True, eq=False)
class _Axes:
    plan: RunPlan = field(repr=False)

    @property
    def case(self) -> Case:
        return self.plan.case

    @property
    def time(self) -> np.ndarray:
        """Time of each stored output, s, shape ``(n_time,)``."""
        return self.plan.time

    @property
    def position(self) -> np.ndarray:
        """Position of the leading wheel, m, shape ``(n_time,)``."""
        return self.plan.position

    @property
    def outputs(self) -> list[str]:
        """Names of the stored outputs."""
        return [o.name for o in self.plan.outputs]

    def unit(self, name: str) -> str:
        """SI unit of an output."""
        return self._spec(name)[1].unit

    @property
    def window(self) -> np.ndarray:
        """Boolean mask of the output times inside the observation window."""
        lo, hi = self.plan.window
        return (self.position >= lo) & (self.position <= hi)

    def describe(self, name: str) -> str:
        """The output in words, e.g. ``'rail acceleration at x = 61.875 m'``."""
        return describe_output(self._spec(name)[1])

    def _sizes(self) -> str:
        c = self.case
        a = c.analysis
        names = self.outputs
        shown = ", ".join(names[:4]) + (f", ... ({len(names)} outputs)" if len(names) > 4 else "")
        pos = self.position
        lo, hi = self.plan.window
        return (
            f"{a.speed_kmh:g} km/h, {c.irregularity.name}, track {c.track.length:g} m, start {a.start!r}; "
            f"{len(self.time)} times {self.time[0]:g}..{self.time[-1]:.4g} s "
            f"(leading wheel {pos[0]:.4g}..{pos[-1]:.4g} m, window {lo:g}..{hi:g} m); "
            f"outputs {shown}"
        )

    def _spec(self, name: str) -> tuple[int, OutputSpec]:
        if not isinstance(name, str):
            raise TypeError(f"output name: must be a str, one of {self.outputs}; got {name!r}")
        for i, o in enumerate(self.plan.outputs):
            if o.name == name:
                return i, o
        raise KeyError(f"{name!r} is not among the outputs of this run: {self.outputs}")


@dataclass(frozen=True, eq=False)
class PemResult(_Axes):
    """Pseudo responses of a PEM run, shape ``(n_output, n_time, n_freq)`` complex.

    A result read from a results file written without the pseudo response
    (:func:`pemtrack.save_result`, ``pseudo=False``) holds the stored PSD and SD instead: ``psd``,
    ``sd`` and ``summary`` work, ``pseudo`` and ``cross_psd`` raise ``ValueError``.
    """

    data: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0, 0), complex))
    wall_time: float = 0.0
    #: PSD per Hz ``(n_output, n_time, n_freq)`` read from a file, when ``data`` is not there
    stored_psd: np.ndarray | None = field(repr=False, default=None)
    #: SD ``(n_output, n_time)`` read from a file, when ``data`` is not there
    stored_sd: np.ndarray | None = field(repr=False, default=None)

    def __repr__(self) -> str:
        return (
            f"PemResult({len(self.frequency)} frequencies {self.frequency[0]:g}..{self.frequency[-1]:g} Hz; "
            f"{self._sizes()}; march {self.wall_time:.3g} s"
            + ("" if self.has_pseudo else "; PSD and SD only, no pseudo response")
            + ")"
        )

    @property
    def has_pseudo(self) -> bool:
        """Whether the complex pseudo response is held (not for a file saved without it)."""
        return self.stored_psd is None

    @property
    def frequency(self) -> np.ndarray:
        """Frequency points, Hz, shape ``(n_freq,)``."""
        return self.plan.frequency

    @property
    def omega(self) -> np.ndarray:
        """Circular frequencies, rad/s."""
        return self.plan.omega

    def pseudo(self, name: str) -> np.ndarray:
        """Complex pseudo response ``ũ(ω_k, t)``, shape ``(n_time, n_freq)``, unit of the output."""
        i = self._spec(name)[0]
        if not self.has_pseudo:
            raise ValueError(
                "this result was read from a file saved without the pseudo response (PSD and SD only): "
                "save it with pemtrack.save_result(res, path, pseudo=True) to keep the phases"
            )
        out: np.ndarray = self.data[i]
        return out

    def psd(self, name: str, per: str = "Hz") -> np.ndarray:
        """Evolutionary one-sided PSD ``|ũ|²``, shape ``(n_time, n_freq)``; ``per`` = 'Hz' or 'rad/s'."""
        factor = _per(per)
        if self.stored_psd is not None:
            hz: np.ndarray = self.stored_psd[self._spec(name)[0]].astype(np.float64)
            return hz if per == "Hz" else hz / (2 * np.pi)
        s: np.ndarray = np.abs(self.pseudo(name)) ** 2
        return s * factor if per == "Hz" else s

    def psd_unit(self, name: str, per: str = "Hz") -> str:
        return _psd_unit(self.unit(name), per)

    def cross_psd(self, a: str, b: str, per: str = "Hz") -> np.ndarray:
        """Cross-PSD ``ũ_a* ũ_b``, shape ``(n_time, n_freq)`` complex."""
        factor = _per(per)
        s: np.ndarray = np.conj(self.pseudo(a)) * self.pseudo(b)
        return s * factor if per == "Hz" else s

    def sd(self, name: str) -> np.ndarray:
        """Standard deviation ``σ(t) = sqrt(Σ_k |ũ(ω_k, t)|² w_k)``, shape ``(n_time,)`` (``w_k``
        the quadrature weights, ``analysis.quadrature``)."""
        if self.stored_sd is not None:
            stored: np.ndarray = self.stored_sd[self._spec(name)[0]]
            return stored
        out: np.ndarray = np.sqrt(self.plan.integrate(self.psd(name, per="rad/s")))
        return out

    def summary(self) -> SummaryTable:
        """Per output, over the observation window: max PSD (per Hz), its frequency and time,
        and the mean SD; a list of dicts that prints as a table (:class:`SummaryTable`)."""
        rows: list[dict[str, Any]] = []
        w = self.window
        for name in self.outputs:
            s = self.psd(name)[w]
            it, ik = np.unravel_index(int(np.argmax(s)), s.shape)
            rows.append(
                {
                    "output": name,
                    "unit": self.unit(name),
                    "max_psd": float(s[it, ik]),
                    "psd_unit": self.psd_unit(name),
                    "frequency": float(self.frequency[ik]),
                    "time": float(self.time[w][it]),
                    "mean_sd": float(self.sd(name)[w].mean()),
                }
            )
        return SummaryTable(rows, self.plan.window)


@dataclass(frozen=True, eq=False)
class MonteCarloResult(_Axes):
    """Ensemble statistics of a Monte Carlo run."""

    n_samples: int = 0
    seed: int = 0
    sum: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    sum_sq: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    kept: tuple[str, ...] = ()
    kept_samples: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    exceed_steps: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    exceed_per_step: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    wall_time: float = 0.0

    def __repr__(self) -> str:
        kept = f"; samples kept of {', '.join(self.kept)}" if self.kept else ""
        return (
            f"MonteCarloResult({self.n_samples} samples, seed {self.seed}; {self._sizes()}{kept}; "
            f"march {self.wall_time:.3g} s)"
        )

    def sd(self, name: str) -> np.ndarray:
        """Ensemble SD about the known zero mean, ``sqrt(Σ_s u_s² / N)``, shape ``(n_time,)``."""
        return np.sqrt(self.sum_sq[:, self._spec(name)[0]] / self.n_samples)

    def mean(self, name: str) -> np.ndarray:
        """Ensemble mean (zero in expectation), shape ``(n_time,)``."""
        return self.sum[:, self._spec(name)[0]] / self.n_samples

    def samples(self, name: str) -> np.ndarray:
        """Sample histories, shape ``(n_time, n_samples)`` (only for outputs kept with ``keep=``)."""
        if name not in self.kept:
            raise KeyError(f"samples of {name!r} were not kept: pass keep=[{name!r}] (kept: {list(self.kept)})")
        out: np.ndarray = self.kept_samples[self.kept.index(name)]
        return out

    @property
    def linearity(self) -> dict[str, float]:
        """Loss-of-contact report: ``|P_j| > P0`` leaves the linear model.

        ``fraction_of_samples``: samples where it happens at least once; ``fraction_of_time``:
        share of (sample, step) pairs where it happens; ``static_wheel_load`` P0 in N (a train's:
        the lightest-loaded wheel's; each wheel is judged against its own).
        """
        n_steps = len(self.exceed_per_step)
        return {
            "static_wheel_load": min(self.case.contact.wheel_loads(self.case.vehicle)),
            "fraction_of_samples": float(np.mean(self.exceed_steps > 0)),
            "fraction_of_time": float(self.exceed_steps.sum() / (n_steps * self.n_samples)),
        }
