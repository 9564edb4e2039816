"""Progress reports per child (issue 7): the data, the charts, the exports.

- :func:`child_progress` reads a child's sessions and attempts from :class:`game.storage.Storage`
  into a :class:`Progress` (plain rows, no database handle kept).
- The four measures: scores per emotion over sessions; time to create a pose; curves created /
  modified / deleted per pose (the thesis' effort measures, Fig. 4.5); mirror success rate.
- :func:`render_figure` draws them with matplotlib (Agg, no pyplot, no global state);
  :func:`to_rgba` gives an ``(H, W, 4) uint8`` image the game blits; :func:`save_png` and
  :func:`save_pdf` export it; :func:`export_csv` / :func:`read_csv` round-trip the raw rows.

Interrupted attempts (the process died) stay in the CSV with their status but are left out of
the charts' averages and rates.
"""

from __future__ import annotations

import csv
import datetime as _dt
import math
import os
from collections import defaultdict
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from statistics import mean, median
from typing import TYPE_CHECKING

import numpy as np

from game.i18n import _, language

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from game.storage import Storage

CSV_SCHEMA = "buildaface.progress/1"

# The seed's user study (sketch-express-thesis.txt): minutes to create a pose, novice vs expert.
SEED_NOVICE_S = 2.43 * 60
SEED_EXPERT_S = 1.96 * 60

# Calm, colour-blind-friendly colours (Okabe-Ito), one per emotion.
EMOTION_COLOURS = {
    "happy": "#E69F00",
    "sad": "#0072B2",
    "angry": "#D55E00",
    "surprised": "#CC79A7",
    "afraid": "#009E73",
    "disgusted": "#56B4E9",
    "neutral": "#999999",
}
EFFORT_COLOURS = ("#009E73", "#E69F00", "#D55E00")


def emotion_label(emotion: str) -> str:
    """The translated name of an emotion (every one written out, so extraction finds them)."""
    labels = {
        "happy": _("happy"),
        "sad": _("sad"),
        "angry": _("angry"),
        "surprised": _("surprised"),
        "afraid": _("afraid"),
        "disgusted": _("disgusted"),
        "neutral": _("neutral"),
    }
    return labels.get(emotion, emotion)


def mode_label(mode: str) -> str:
    labels = {"build": _("Build a face"), "mimic": _("Mimic"), "mirror": _("Mirror"),
              "become": _("Become")}  # fmt: skip
    return labels.get(mode, mode)


@dataclass(frozen=True)
class AttemptRow:
    """One attempt as exported: everything the charts use, nothing that identifies a child
    beyond the display name the therapist chose."""

    child: str
    session: int  # 1-based session number for this child
    session_started: str  # ISO 8601 UTC
    attempt_id: int
    mode: str
    emotion: str
    target_pose: str
    started: str  # ISO 8601 UTC
    duration_s: float | None
    status: str
    success: bool
    time_to_success_s: float | None
    best_score: float | None
    curves_created: int
    curves_modified: int
    curves_deleted: int
    clicks: int

    @property
    def counts(self) -> bool:
        """Whether the charts use this row (an interrupted attempt is only listed)."""
        return self.status in ("done", "abandoned")

    @property
    def created(self) -> bool:
        """A pose the child made (not one saved straight from a preset tap)."""
        return self.counts and not self.target_pose.startswith("preset:")

    @property
    def estimated(self) -> bool:
        """Its emotion is the nearest preset's by the scorer, not a target."""
        return self.target_pose.startswith("nearest:")


@dataclass(frozen=True)
class ScoreRow:
    attempt_id: int
    t: float
    overall: float
    brows: float | None
    eyes: float | None
    mouth: float | None


@dataclass(frozen=True)
class Progress:
    child: str
    sessions: tuple[tuple[int, str], ...]  # (session number, ISO start)
    rows: tuple[AttemptRow, ...]
    scores: tuple[ScoreRow, ...] = ()

    # -------------------------------------------------------------- the four measures

    def scores_per_emotion(self) -> dict[str, list[tuple[int, float]]]:
        """emotion -> [(session number, mean best score of that session's attempts)]."""
        acc: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
        for r in self.rows:
            if r.counts and r.emotion and r.best_score is not None:
                acc[r.emotion][r.session].append(r.best_score)
        return {
            emo: [(s, mean(v)) for s, v in sorted(by_session.items())]
            for emo, by_session in sorted(acc.items())
        }

    def time_to_pose(self) -> list[tuple[int, float]]:
        """[(session number, median seconds to a matching pose)] over build and mimic
        attempts that reached a match."""
        acc: dict[int, list[float]] = defaultdict(list)
        for r in self.rows:
            if r.created and r.mode in ("build", "mimic") and r.time_to_success_s is not None:
                acc[r.session].append(r.time_to_success_s)
        return [(s, median(v)) for s, v in sorted(acc.items())]

    def effort_per_pose(self) -> list[tuple[int, int, int, int]]:
        """[(attempt id, curves created, modified, deleted)] for each build/mimic pose the
        child created (a preset saved as it was is not a created pose)."""
        return [
            (r.attempt_id, r.curves_created, r.curves_modified, r.curves_deleted)
            for r in self.rows
            if r.created and r.mode in ("build", "mimic")
        ]

    def modified_per_pose(self) -> list[tuple[int, float]]:
        """[(session number, mean curves modified per created pose)]: the seed's effort trend
        (editing is where 79 % of the clicks went)."""
        acc: dict[int, list[int]] = defaultdict(list)
        for r in self.rows:
            if r.created and r.mode in ("build", "mimic") and r.status == "done":
                acc[r.session].append(r.curves_modified)
        return [(s, mean(v)) for s, v in sorted(acc.items())]

    def mirror_success_rate(self) -> list[tuple[int, float, int]]:
        """[(session number, successes / mirror attempts, mirror attempts)]."""
        acc: dict[int, list[bool]] = defaultdict(list)
        for r in self.rows:
            if r.counts and r.mode == "mirror":
                acc[r.session].append(r.success)
        return [(s, sum(v) / len(v), len(v)) for s, v in sorted(acc.items())]


def _iso(t: float | None) -> str:
    if t is None:
        return ""
    return _dt.datetime.fromtimestamp(t, _dt.UTC).isoformat(timespec="seconds")


def child_progress(storage: Storage, child_id: int) -> Progress:
    child = storage.child(child_id)
    sessions = storage.sessions(child_id)
    number = {s.id: i + 1 for i, s in enumerate(sessions)}
    started = {s.id: _iso(s.started_at) for s in sessions}
    rows, scores = [], []
    for a in storage.attempts(child_id=child_id):
        rows.append(
            AttemptRow(
                child=child.display_name,
                session=number[a.session_id],
                session_started=started[a.session_id],
                attempt_id=a.id,
                mode=a.mode,
                emotion=a.emotion or "",
                target_pose=a.target_pose or "",
                started=_iso(a.started_at),
                duration_s=a.duration,
                status=a.status,
                success=a.success,
                time_to_success_s=a.time_to_success,
                best_score=a.best_score,
                curves_created=a.curves_created,
                curves_modified=a.curves_modified,
                curves_deleted=a.curves_deleted,
                clicks=a.clicks,
            )
        )
        scores.extend(
            ScoreRow(a.id, s.t, s.overall, s.brows, s.eyes, s.mouth) for s in storage.scores(a.id)
        )
    return Progress(
        child=child.display_name,
        sessions=tuple((number[s.id], started[s.id]) for s in sessions),
        rows=tuple(rows),
        scores=tuple(scores),
    )


# ---------------------------------------------------------------------------------- charts


def _session_labels(progress: Progress) -> dict[int, str]:
    from babel.dates import format_date

    out = {}
    for n, iso in progress.sessions:
        try:
            day = _dt.datetime.fromisoformat(iso).date()
            out[n] = f"{n}\n{format_date(day, format='d MMM', locale=language())}"
        except ValueError:
            out[n] = str(n)
    return out


def _empty(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="#777777")
    ax.set_xticks([])
    ax.set_yticks([])


def render_figure(
    progress: Progress, size_px: tuple[int, int] = (1200, 800), dpi: int = 100, title: bool = True
):
    """The report as a matplotlib Figure (2x2 charts) of ``size_px`` (width, height) pixels.
    ``title``: the child's name on top (off where the game shows it already)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi, facecolor="white")
    axes = fig.subplots(2, 2)
    labels = _session_labels(progress)
    none = _("No attempts yet")
    if title:
        fig.suptitle(_("Progress of {name}").format(name=progress.child), fontsize=14)

    ax = axes[0][0]
    ax.set_title(_("Score per emotion"))
    series = progress.scores_per_emotion()
    if series:
        for emo, pts in series.items():
            xs, ys = zip(*pts, strict=True)
            ax.plot(
                xs,
                ys,
                marker="o",
                color=EMOTION_COLOURS.get(emo, "#444444"),
                label=emotion_label(emo),
            )
        ax.set_ylim(0, 100)
        ax.set_ylabel(_("score (0-100)"))
        ax.legend(fontsize=8, loc="lower right")
        _session_axis(ax, labels)
    else:
        _empty(ax, none)

    ax = axes[0][1]
    ax.set_title(_("Time to create a pose"))
    ttp = progress.time_to_pose()
    if ttp:
        xs, ys = zip(*ttp, strict=True)
        ax.plot(xs, ys, marker="o", color="#0072B2", label=_("this child"))
        # the seed's user study: 2.43 min (novices) and 1.96 min (experts) per pose
        for sec, name, style in (
            (SEED_NOVICE_S, _("novices, seed study"), "--"),
            (SEED_EXPERT_S, _("experts, seed study"), ":"),
        ):
            ax.axhline(sec, color="#999999", linestyle=style, linewidth=1, label=name)
        ax.set_ylim(0, max(max(ys), SEED_NOVICE_S) * 1.2 + 1)
        ax.set_ylabel(_("seconds (median)"))
        mpp = progress.modified_per_pose()
        if mpp:
            from matplotlib.ticker import MaxNLocator

            twin = ax.twinx()
            mx, my = zip(*mpp, strict=True)
            twin.plot(mx, my, marker="s", color="#D55E00", label=_("curves modified per pose"))
            twin.set_ylim(0, max(my) * 1.3 + 1)
            twin.yaxis.set_major_locator(MaxNLocator(integer=True))
            twin.set_ylabel(_("curves modified per pose"))
            twin.legend(fontsize=7, loc="upper right")
        ax.legend(fontsize=7, loc="upper left")
        _session_axis(ax, labels)
    else:
        _empty(ax, none)

    ax = axes[1][0]
    ax.set_title(_("Curves per pose"))
    effort = progress.effort_per_pose()
    if effort:
        x = np.arange(1, len(effort) + 1)
        created, modified, deleted = (np.array([e[k] for e in effort]) for k in (1, 2, 3))
        names = (_("created"), _("modified"), _("deleted"))
        bottom = np.zeros(len(effort))
        for values, name, colour in zip(
            (created, modified, deleted), names, EFFORT_COLOURS, strict=True
        ):
            ax.bar(x, values, bottom=bottom, color=colour, label=name)
            bottom = bottom + values
        from matplotlib.ticker import MaxNLocator

        ax.set_xlabel(_("pose"))
        ax.set_ylabel(_("curves"))
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # curves come whole
        ax.legend(fontsize=8)
        if len(effort) <= 20:
            ax.set_xticks(x)
    else:
        _empty(ax, none)

    ax = axes[1][1]
    ax.set_title(_("Mirror success rate"))
    mirror = progress.mirror_success_rate()
    if mirror:
        xs = [m[0] for m in mirror]
        ax.bar(xs, [100 * m[1] for m in mirror], color="#56B4E9")
        for x_, (_s, rate, n) in zip(xs, mirror, strict=True):
            ax.text(x_, 100 * rate + 2, f"{round(100 * rate)}% ({n})", ha="center", fontsize=8)
        ax.set_ylim(0, 110)
        ax.set_ylabel(_("mirror attempts matched (per cent)"))
        _session_axis(ax, labels)
    else:
        _empty(ax, none)

    top = 0.9 if title else 0.94
    fig.subplots_adjust(left=0.07, right=0.98, top=top, bottom=0.1, hspace=0.45, wspace=0.2)
    return fig


def _session_axis(ax, labels: dict[int, str]) -> None:
    ticks = sorted(labels)
    if len(ticks) > 12:
        step = math.ceil(len(ticks) / 12)
        ticks = ticks[::step]
    ax.set_xticks(ticks, [labels[t] for t in ticks], fontsize=8)
    ax.set_xlabel(_("session"))
    if ticks:
        ax.set_xlim(min(labels) - 0.5, max(labels) + 0.5)


def to_rgba(fig: Figure) -> np.ndarray:
    """The figure rendered by Agg: ``(H, W, 4) uint8`` RGBA (for ``pygame.image.frombuffer``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba()).copy()


def render_rgba(progress: Progress, size_px: tuple[int, int], title: bool = True) -> np.ndarray:
    """The report as an ``(H, W, 4) uint8`` image of exactly ``size_px`` (width, height)."""
    img = to_rgba(render_figure(progress, size_px, title=title))
    h, w = size_px[1], size_px[0]
    out = np.full((h, w, 4), 255, np.uint8)
    out[: min(h, img.shape[0]), : min(w, img.shape[1])] = img[:h, :w]
    return out


def save_png(progress: Progress, path: str | os.PathLike, size_px=(1600, 1000)) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = render_figure(progress, size_px)
    FigureCanvasAgg(fig).print_png(str(path))
    return path


def save_pdf(progress: Progress, path: str | os.PathLike) -> Path:
    """A one-page A4-landscape PDF of the charts."""
    from matplotlib.backends.backend_pdf import FigureCanvasPdf

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = render_figure(progress, (1169, 827), dpi=100)
    FigureCanvasPdf(fig).print_pdf(str(path))
    return path


# -------------------------------------------------------------------------------------- CSV

ATTEMPT_FIELDS = tuple(f.name for f in fields(AttemptRow))
SCORE_FIELDS = tuple(f.name for f in fields(ScoreRow))


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(value)  # shortest exact round-trip form
    return str(value)


def export_csv(progress: Progress, path: str | os.PathLike) -> Path:
    """The raw attempts, one per line (UTF-8, header row). Scores over time go to
    ``<stem>_scores.csv`` beside it. Returns the attempts file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(ATTEMPT_FIELDS)
        for r in progress.rows:
            w.writerow([_cell(v) for v in asdict(r).values()])
    with open(scores_path(path), "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(SCORE_FIELDS)
        for s in progress.scores:
            w.writerow([_cell(v) for v in asdict(s).values()])
    return path


def scores_path(path: str | os.PathLike) -> Path:
    path = Path(path)
    return path.with_name(f"{path.stem}_scores{path.suffix or '.csv'}")


def _opt_float(text: str) -> float | None:
    return None if text == "" else float(text)


def read_csv(path: str | os.PathLike) -> Progress:
    """Read back what :func:`export_csv` wrote (a ValueError names a bad line)."""
    path = Path(path)
    rows = []
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        if tuple(reader.fieldnames or ()) != ATTEMPT_FIELDS:
            raise ValueError(f"{path}: expected the columns {', '.join(ATTEMPT_FIELDS)}")
        for line, d in enumerate(reader, start=2):
            try:
                rows.append(
                    AttemptRow(
                        child=d["child"],
                        session=int(d["session"]),
                        session_started=d["session_started"],
                        attempt_id=int(d["attempt_id"]),
                        mode=d["mode"],
                        emotion=d["emotion"],
                        target_pose=d["target_pose"],
                        started=d["started"],
                        duration_s=_opt_float(d["duration_s"]),
                        status=d["status"],
                        success=d["success"] == "1",
                        time_to_success_s=_opt_float(d["time_to_success_s"]),
                        best_score=_opt_float(d["best_score"]),
                        curves_created=int(d["curves_created"]),
                        curves_modified=int(d["curves_modified"]),
                        curves_deleted=int(d["curves_deleted"]),
                        clicks=int(d["clicks"]),
                    )
                )
            except (KeyError, ValueError) as exc:
                raise ValueError(f"{path}: line {line}: {exc}") from exc
    scores = []
    sp = scores_path(path)
    if sp.exists():
        with open(sp, newline="", encoding="utf-8") as fh:
            for d in csv.DictReader(fh):
                scores.append(
                    ScoreRow(
                        int(d["attempt_id"]),
                        float(d["t"]),
                        float(d["overall"]),
                        _opt_float(d["brows"]),
                        _opt_float(d["eyes"]),
                        _opt_float(d["mouth"]),
                    )
                )
    sessions = sorted({(r.session, r.session_started) for r in rows})
    child = rows[0].child if rows else ""
    return Progress(child, tuple(sessions), tuple(rows), tuple(scores))
