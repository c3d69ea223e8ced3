"""A plan's pictures drawn in forked processes, started before planning, while it plans.

Why: in a fresh `gcs-planner plan` of the paper's map 4, importing matplotlib and encoding the
three PNGs took ~1.2 s of a ~3.3 s process (docs/performance.md), all after the path was
known. Forked right after the scenario is loaded, a leader process imports matplotlib and the
plot modules and draws a throw-away PNG (fonts, Agg) while the parent plans, then starts one
worker per further share of the pictures, each inheriting that warm state. A view's worker
draws the view's backdrop at once, the terrain and threats that do not depend on the path
(`plots.scene.Backdrop`), in the time the planner leaves the second core idle. Once the path is
sent each worker draws its share (the convergence curves; the altitude profile; the top view's
paths; the 3-D view's paths) on its own core; the parent writes the mission files meanwhile
and waits for all before its output folder is committed. Where fork is unavailable the
pictures are drawn in-process, whole.

Fork before anything starts threads (numba's pool, OMPL): the workers are plain Python.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import traceback
from pathlib import Path
from typing import Any

import numpy as np

# the pictures each worker draws, in the order the workers start; the leader draws the last share.
# With their backdrops drawn beforehand the views take ~0.1 s apiece once the path is known, the
# convergence curves and the altitude profile ~0.1 s and ~0.2 s: one worker each, so the last
# picture is done ~0.2 s after the path (docs/performance.md)
SHARES: tuple[tuple[str, ...], ...] = (("convergence",), ("profile",), ("topview",), ("view3d",))
VIEWS = ("view3d", "topview")  # the pictures with a path-independent backdrop


def backdrops(scenario: Any, names: tuple[str, ...]) -> dict[str, Any]:
    """The backdrops of the named views among `names`, drawn now; {} if drawing fails (the
    picture is then drawn whole when the path comes, and reports its own error)."""
    from ..plots.scene import backdrop_3d, backdrop_top

    make = {"view3d": backdrop_3d, "topview": backdrop_top}
    try:
        return {name: make[name](scenario) for name in names if name in VIEWS}
    except Exception:
        return {}


def draw(scenario: Any, names: tuple[str, ...], label: str, waypoints: np.ndarray, history: np.ndarray,
         violations: list[Any], stage: Path, battery: Any = None, ready: dict[str, Any] | None = None) -> None:
    """Draw the named pictures of one planned path into `stage` (plots/ does the drawing), over
    the backdrops in `ready` where they were drawn beforehand (each is used once); `battery`
    (a `mission.energy.BatteryProfile`, or None) adds the profile's battery line."""
    from ..plots.convergence import plot_convergence
    from ..plots.profile import plot_profile
    from ..plots.scene import backdrop_3d, backdrop_top, finish_3d, finish_top

    ready = ready or {}
    paths = {label: waypoints}
    for name in names:
        if name == "view3d":
            finish_3d(ready.pop(name, None) or backdrop_3d(scenario), scenario, paths, stage / "view3d.png")
        elif name == "topview":
            finish_top(ready.pop(name, None) or backdrop_top(scenario), scenario, paths, stage / "topview.png")
        elif name == "convergence":
            plot_convergence({label: history}, stage / "convergence.png", title=f"{scenario.name}: convergence",
                             ylabel="best cost (penalised while infeasible)")
        elif name == "profile":
            plot_profile(scenario, waypoints, stage / "profile.png", violations=violations, battery=battery)
        else:
            raise ValueError(f"unknown picture {name!r}")


def _warm() -> None:
    """Import matplotlib and the plot modules and draw one throw-away PNG (fonts, Agg, PIL)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..plots import convergence, profile, scene  # noqa: F401  (the expensive imports)

    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    ax.set_title("warm")
    fig.savefig(io.BytesIO(), format="png")
    plt.close(fig)


def _serve(conn: Any, scenario: Any, names: tuple[str, ...]) -> None:
    """Draw the share's backdrops, wait for one job, draw it over them, report None (done) or
    the traceback."""
    ready = backdrops(scenario, names)
    job = conn.recv()
    if job is None:
        return
    try:
        draw(scenario, names, *job, ready=ready)
        conn.send(None)
    except OSError as exc:  # a full disk, say: the parent raises it as the OSError it is, naming the file
        conn.send((exc.errno, exc.strerror, exc.filename))
    except Exception:
        conn.send(traceback.format_exc())


def _leader(conns: list[Any], scenario: Any) -> None:
    """Warm matplotlib once, then fork one worker per further share (they inherit the warm
    state: one import for all), and serve the last share here; each draws its backdrops at once."""
    try:
        _warm()
    except Exception:  # reported when the job arrives and drawing fails
        pass
    children = []
    for conn, names in list(zip(conns, SHARES))[:-1]:
        pid = os.fork()
        if pid == 0:
            try:
                _serve(conn, scenario, names)
            finally:
                os._exit(0)
        children.append(pid)
    _serve(conns[-1], scenario, SHARES[-1])
    for pid in children:
        os.waitpid(pid, 0)


class PictureWorkers:
    """Forked picture processes for one scenario: `start()`, later `draw(...)` and `wait()`."""

    def __init__(self, scenario: Any):
        self.scenario = scenario
        self._proc: Any = None  # the leader process; it forks the others
        self._conns: list[tuple[Any, tuple[str, ...]]] = []

    def start(self) -> "PictureWorkers":
        if "fork" not in mp.get_all_start_methods():
            return self
        ctx = mp.get_context("fork")
        pipes = [ctx.Pipe() for _ in SHARES]
        proc = ctx.Process(target=_leader, args=([child for _, child in pipes], self.scenario))
        proc.start()
        for _, child in pipes:
            child.close()
        self._proc = proc
        self._conns = [(parent, names) for (parent, _), names in zip(pipes, SHARES)]
        return self

    def draw(self, label: str, waypoints: np.ndarray, history: np.ndarray, violations: list[Any],
             stage: Path, battery: Any = None) -> None:
        """Hand the path (and its hard-limit violations, drawn red on the profile; the battery
        line, if any) to the workers, or draw in-process when none started."""
        if self._proc is None:
            draw(self.scenario, sum(SHARES, ()), label, waypoints, history, violations, stage, battery)
            return
        for conn, _ in self._conns:
            conn.send((label, np.asarray(waypoints), np.asarray(history), list(violations), Path(stage), battery))

    def wait(self) -> None:
        """Block until every worker has drawn; raise RuntimeError with a worker's traceback."""
        if self._proc is None:
            return
        errors = []
        for conn, names in self._conns:
            try:
                message = conn.recv()
            except EOFError:
                message = f"the picture worker for {', '.join(names)} stopped without a word"
            if message:
                errors.append(message)
        self._stop()
        for error in errors:
            if isinstance(error, tuple):
                raise OSError(*error)
        if errors:
            raise RuntimeError("drawing the pictures failed:\n" + "\n".join(errors))

    def close(self) -> None:
        """Stop workers that never got a job (planning failed); a no-op after `wait`."""
        if self._proc is None:
            return
        for conn, _ in self._conns:
            try:
                conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        self._stop()

    def _stop(self) -> None:
        self._proc.join(timeout=10)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join()
        for conn, _ in self._conns:
            conn.close()
        self._proc, self._conns = None, []
