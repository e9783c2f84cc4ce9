"""The paper's section 5, end to end: the three protocols, their metrics, tables and figures.

- 5.1, the k_d sweep: manual compensation from a 6 mm offset along z (models/scenarios/
  kd_sweep.yaml), k_d in ``KD_VALUES``.
- 5.2.1, translational: fixture along world y, none / manual (k_d 0.9) / autonomous (k_V 5)
  (models/scenarios/translational.yaml).
- 5.2.2, rotational: TCP at the tool tip, 45 deg inclination, a 360 deg pivot back and forth
  about world z, fixture angular about world z (models/scenarios/rotational.yaml).

The manual trials read eqs. 15-17 per rotational / translational block (the scenarios'
``manual_coupling: per_type``, as the paper's secs. 4.2 and 6 describe); the translational
and rotational protocols also run eq. 15 literally (one 6-D direction, ``joint``) as the
extra row ``MANUAL_JOINT``.

Every number comes from a simulation of the station (``vfdrake.sim.station``); the paper's
values (``PAPER_TABLE_I``, ``PAPER_TABLE_II``) are only printed beside them. ``--quick``
runs each trial shorter with its motion scaled in time and amplitude by the same factor, so
the hand's speeds and forces are those of the full run.
"""

import concurrent.futures
import dataclasses
import json
import multiprocessing
import pathlib
import platform
import sys
import time

import numpy as np

from vfdrake.core.metrics import trial_metrics
from vfdrake.resources import MODELS_DIR
from vfdrake.sim.scenario import LoadScenario

SCENARIO_DIR = MODELS_DIR / "scenarios"
"""The protocols' scenario files (repository root ``models/scenarios/``)."""

KD_VALUES = (0.0, 0.3, 0.6, 0.9, 1.0)
QUICK_KD_VALUES = (0.0, 0.5, 0.9)
COMPENSATIONS = ("none", "manual", "autonomous")
MANUAL_JOINT = "manual_joint"
"""The extra row of Tables I and II: manual compensation with eq. 15 as one 6-D direction."""
ROW_LABELS = {"none": "none", "manual": "manual", "autonomous": "autonomous",
              MANUAL_JOINT: "manual, eq. 15 as one 6-D direction"}
QUICK_TIME_SCALE = {"kd_sweep": 0.5, "translational": 0.2, "rotational": 0.15}

PAPER_TABLE_I = {"none": (6.4582, 0.3044), "manual": (0.1006, 0.3492),
                 "autonomous": (0.1012, 0.0831)}
"""Paper, Table I (translational): (mean position error mm, mean orientation error deg)."""
PAPER_TABLE_II = {"none": (3.1758, 2.4977), "manual": (3.4864, 0.0440),
                  "autonomous": (0.435, 0.0495)}
"""Paper, Table II (rotational), as Table I."""


@dataclasses.dataclass
class TrialResult:
    """One simulated trial: its logs (columns are samples, every scenario.log_period) and
    metrics. Arrays: times (N,) s; robot_state (2n, N), the plant's [q; v]; e and e_V
    (6, N), the pose and deviation errors [e_r; e_p] in W [rad; m]; p_WC (3, N) m and
    rpy_WC (3, N) rad, the TCP pose; F_H_W and wrench (6, N), the true hand wrench at the
    grasp and the F/T chain's estimate at C [N*m; N]. ``metrics``: ``trial_metrics``
    (eq. 19) over the trial proper, from the hand's grasp on."""

    name: str
    times: np.ndarray
    robot_state: np.ndarray
    e: np.ndarray
    e_V: np.ndarray
    p_WC: np.ndarray
    rpy_WC: np.ndarray
    F_H_W: np.ndarray
    wrench: np.ndarray
    metrics: dict
    sim_seconds: float
    wall_seconds: float


LOGGED_OUTPUTS = ("robot_state", "e", "e_V", "F_H_W", "wrench")
"""The station outputs a trial logs (at the scenario's log_period)."""


def simulate(scenario, meshcat=None, realtime_rate=0.0, duration=None, replay_path=None):
    """Runs ``scenario`` and returns its TrialResult: the one way to run a trial.

    Args:
        scenario: vfdrake.sim.scenario.Scenario.
        meshcat: a pydrake.geometry.Meshcat to draw the run in (robot and fixture scene,
            30 Hz); None draws nothing unless ``replay_path`` is given.
        realtime_rate: target simulated seconds per wall second; 0 runs as fast as possible.
        duration: simulated seconds, > scenario.hand.grasp_time; None: scenario.duration.
        replay_path: if given, the run is recorded (not drawn live) and written there as an
            offline Meshcat replay HTML (``vfdrake.visualization.scene.export_replay``); with no
            ``meshcat``, one is started (skipped with a note on stderr if that fails).
    """
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from vfdrake.sim.station import MakePA10Station

    duration = _checked_duration(scenario, duration)
    if not (isinstance(realtime_rate, (int, float)) and realtime_rate >= 0):
        raise ValueError(f"realtime_rate: expected a number >= 0 (0: as fast as possible), "
                         f"got {realtime_rate!r}")
    start = time.perf_counter()
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakePA10Station(scenario))
    loggers = {name: LogVectorOutput(station.GetOutputPort(name), builder, scenario.log_period)
               for name in LOGGED_OUTPUTS}
    meshcat = _add_meshcat(builder, station, meshcat, replay_path)
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    station.InitializeContext(context)
    simulator.set_target_realtime_rate(realtime_rate)
    if meshcat is not None and replay_path is not None:
        _visualization().start_replay_recording(meshcat)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    if meshcat is not None and replay_path is not None:
        _visualization().export_replay(meshcat, replay_path)
    logs = {name: logger.FindLog(context) for name, logger in loggers.items()}
    return _trial_result(scenario, station, logs, duration, time.perf_counter() - start)


def _checked_duration(scenario, duration):
    duration = scenario.duration if duration is None else duration
    grasp = scenario.hand.grasp_time
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) \
            or not duration > grasp:
        raise ValueError(f"duration: expected a number of seconds > hand.grasp_time "
                         f"({grasp:g} s; the trial starts at the grasp), got {duration!r}")
    return float(duration)


def _visualization():
    """The vfdrake.visualization.scene module (imported on first use: it needs pydrake.geometry)."""
    from vfdrake.visualization import scene as module
    return module


def _add_meshcat(builder, station, meshcat, replay_path):
    """Draws the station in ``meshcat``, started here for a replay when None; returns it."""
    if meshcat is None and replay_path is None:
        return None
    if meshcat is None:
        try:
            from pydrake.geometry import Meshcat
            meshcat = Meshcat()
        except RuntimeError as error:
            print(f"vfdrake: no Meshcat replay ({error})", file=sys.stderr)
            return None
    _visualization().AddStationVisualization(builder, station, meshcat)
    return meshcat


def _trial_result(scenario, station, logs, duration, wall_seconds):
    from pydrake.math import RollPitchYaw

    times = logs["e_V"].sample_times()
    data = {name: log.data() for name, log in logs.items()}
    q = data["robot_state"][:station.plant.num_positions()]
    poses = [station.X_WC(q[:, i]) for i in range(q.shape[1])]
    trial = _from_grasp(times, scenario.hand.grasp_time)
    return TrialResult(
        name=scenario.name, times=times, **data,
        p_WC=np.column_stack([X.translation() for X in poses]),
        rpy_WC=np.column_stack([RollPitchYaw(X.rotation()).vector() for X in poses]),
        metrics=trial_metrics(times[trial], data["e_V"][:, trial]),  # inf: never settles
        sim_seconds=duration, wall_seconds=wall_seconds)


def _from_grasp(times, grasp_time):
    """Samples of the trial proper: from the hand's grasp on (the start-up bias before)."""
    return times >= grasp_time - 1e-9


def load_scenario(path):
    """The Scenario in the YAML file ``path``; a one-line ValueError naming the file when it
    is missing, empty or not a mapping of scenario fields (``LoadScenario`` otherwise)."""
    import yaml
    from pydrake.common.yaml import yaml_load

    path = pathlib.Path(path)
    if path.is_file():
        text = path.read_text()
        try:
            data = yaml_load(data=text) if text.strip() else None
        except yaml.YAMLError:
            data = {}  # LoadScenario reports the YAML error in one line
        if not isinstance(data, dict):
            got = "an empty file" if data is None else f"a {type(data).__name__}"
            raise ValueError(f"{path}: expected a mapping of scenario fields (name: ..., "
                             f"duration: ..., X_WT: ..., see models/scenarios/), got {got}")
    return LoadScenario(path)


def run_trial(scenario):
    """The metrics (dict of floats) of one simulated trial; ``vfdrake.experiments.sweep``'s trial."""
    return simulate(scenario).metrics


def protocol_scenarios(quick=False):
    """The reproduction's trials: list of (group, label, Scenario), group one of
    "kd_sweep", "translational", "rotational"; label the k_d, the compensation or
    ``MANUAL_JOINT`` (manual with ``manual_coupling`` "joint")."""
    trials = []
    kd_base = _scaled(LoadScenario(SCENARIO_DIR / "kd_sweep.yaml"), quick, "kd_sweep")
    for k_d in (QUICK_KD_VALUES if quick else KD_VALUES):
        controller = dataclasses.replace(kd_base.controller, k_d=k_d)
        trials.append(("kd_sweep", k_d, dataclasses.replace(
            kd_base, name=f"kd_sweep_kd{k_d:g}", compensation="manual", controller=controller)))
    for group in ("translational", "rotational"):
        base = _scaled(LoadScenario(SCENARIO_DIR / f"{group}.yaml"), quick, group)
        for compensation in COMPENSATIONS:
            trials.append((group, compensation, dataclasses.replace(
                base, name=f"{group}_{compensation}", compensation=compensation)))
        joint = dataclasses.replace(base.controller, manual_coupling="joint")
        trials.append((group, MANUAL_JOINT, dataclasses.replace(
            base, name=f"{group}_{MANUAL_JOINT}", compensation="manual", controller=joint)))
    return trials


def _scaled(scenario, quick, group):
    """The quick variant: duration, motion period and amplitude times the group's factor,
    which keeps the hand's speeds (and so its forces) those of the full trial."""
    if not quick:
        return scenario
    factor = QUICK_TIME_SCALE[group]
    grasp = scenario.hand.grasp_time
    motion = dataclasses.replace(scenario.motion, period=factor * scenario.motion.period,
                                 amplitude=factor * scenario.motion.amplitude)
    return dataclasses.replace(scenario, motion=motion,
                               duration=grasp + factor * (scenario.duration - grasp))


class ReproductionFailed(Exception):
    """Some trials of ``reproduce`` failed; the others' results are in results.json."""


def reproduce(out_dir, quick=False, workers=2, replay=True, progress=None):
    """Runs every trial, writes results.json, tables.md and the figures to ``out_dir``.

    results.json is rewritten as each trial finishes, so the finished trials' results stay
    on disk if a later one fails or the run is interrupted; its ``meta`` says which trials
    ``failed`` (with the error), which are ``not_finished`` (interrupted or never started),
    and whether it is ``complete``.

    Args:
        out_dir: output directory (created).
        quick: shorter trials (see QUICK_TIME_SCALE) and a 3-value k_d sweep.
        workers: parallel worker processes (1 runs in this process).
        replay: write a Meshcat replay HTML per trial into ``out_dir/replays``.
        progress: callable(done, total, label) after each trial; None prints a bar to stderr.

    Returns:
        the results dict (DESIGN's results.json schema).

    Raises:
        ReproductionFailed: one or more trials raised (the others still ran); its message
            is one line naming them. KeyboardInterrupt passes through once results.json
            holds what finished.
    """
    from vfdrake.experiments import plots

    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if replay:
        (out_dir / "replays").mkdir(exist_ok=True)
    trials = protocol_scenarios(quick)
    outcomes, failed = {}, {}
    start = time.perf_counter()

    def write_results():
        results = _results(trials, outcomes, failed, quick, time.perf_counter() - start)
        _write_atomically(out_dir / "results.json",
                          json.dumps(results, indent=2, default=_json_default))
        return results

    try:
        for i, outcome in _run_trials(trials, out_dir / "replays" if replay else None, workers,
                                      progress or _print_progress):
            if isinstance(outcome, TrialResult):
                outcomes[i] = outcome
            else:
                failed[trials[i][2].name] = outcome
            write_results()
    finally:  # also on KeyboardInterrupt: keep what finished
        results = write_results()
    (out_dir / "tables.md").write_text(format_tables(results))
    if failed:
        first = next(iter(failed.items()))
        raise ReproductionFailed(
            f"{len(failed)} of {len(trials)} trials failed (first: {first[0]}: {first[1]}); "
            f"the {len(outcomes)} finished and every error are in {out_dir / 'results.json'}")
    plots.write_figures(out_dir, {trials[i][:2]: outcome for i, outcome in outcomes.items()})
    return results


def _run_trials(trials, replay_dir, workers, progress):
    """Yields (index, TrialResult or one-line error text) for each trial as it finishes."""
    jobs = [(scenario, None if replay_dir is None
             else str(replay_dir / f"{scenario.name}.html"))
            for _, _, scenario in trials]
    finished = _in_this_process(jobs) if workers <= 1 else _in_workers(jobs, workers)
    for done, (i, outcome) in enumerate(finished, start=1):
        yield i, outcome
        progress(done, len(jobs), trials[i][2].name)


def _in_this_process(jobs):
    for i, (scenario, replay_path) in enumerate(jobs):
        try:
            outcome = simulate(scenario, replay_path=replay_path)
        except Exception as error:  # noqa: BLE001 - one trial's failure, reported by name
            outcome = _one_line(error)
        yield i, outcome


def _in_workers(jobs, workers):
    with concurrent.futures.ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context("fork")) as executor:
        futures = {executor.submit(simulate, scenario, replay_path=replay_path): i
                   for i, (scenario, replay_path) in enumerate(jobs)}
        try:
            for future in concurrent.futures.as_completed(futures):
                error = future.exception()
                yield futures[future], future.result() if error is None else _one_line(error)
        finally:  # interrupted: start no more trials
            for future in futures:
                future.cancel()


def _one_line(error):
    return " ".join(f"{type(error).__name__}: {error}".split())


def _write_atomically(path, text):
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    partial.replace(path)


def _print_progress(done, total, label):
    width = 30
    filled = round(width * done / total)
    print(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label:<28}",
          end="\n" if done == total else "", file=sys.stderr, flush=True)


def _results(trials, outcomes, failed, quick, wall_seconds):
    """The results.json dict of the finished trials (``outcomes``: index -> TrialResult)
    and of the ``failed`` ones (name -> error text)."""
    from importlib.metadata import version

    results = {"translational": {}, "rotational": {}, "kd_sweep": []}
    for i, outcome in sorted(outcomes.items()):
        group, label, _ = trials[i]
        metrics = {k: (v if np.isfinite(v) else None) for k, v in outcome.metrics.items()}
        if group == "kd_sweep":
            results["kd_sweep"].append({"k_d": label, **metrics})
        else:
            results[group][label] = metrics
    finished = list(outcomes.values())
    results["meta"] = {
        "quick": quick,
        "complete": len(finished) == len(trials),
        "failed": dict(failed),
        "not_finished": [scenario.name for i, (_, _, scenario) in enumerate(trials)
                    if i not in outcomes and scenario.name not in failed],
        "versions": {"vfdrake": _vfdrake_version(), "drake": version("drake"),
                     "numpy": np.__version__, "python": platform.python_version()},
        "simulated_seconds": float(sum(o.sim_seconds for o in finished)),
        "wall_seconds": float(wall_seconds),
        "trial_wall_seconds": {o.name: float(o.wall_seconds) for o in finished},
    }
    return results


def _vfdrake_version():
    import vfdrake
    return vfdrake.__version__


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serializable: {value!r}")


NOT_FINISHED = "(not finished)"


def format_tables(results):
    """Tables I and II (simulated beside the paper) and the k_d sweep, as Markdown."""
    lines = []
    for title, group, paper in (("Table I: translational VF", "translational", PAPER_TABLE_I),
                                ("Table II: rotational VF", "rotational", PAPER_TABLE_II)):
        lines += [f"### {title} (mean errors over the trial, eq. 19)", "",
                  "| control | position (mm), sim | position (mm), paper "
                  "| orientation (deg), sim | orientation (deg), paper |",
                  "|---|---|---|---|---|"]
        for label in COMPENSATIONS + (MANUAL_JOINT,):
            row = results[group].get(label)  # None: the trial did not finish
            simulated = [NOT_FINISHED if row is None else f"{row[key]:.4f}" for key in
                         ("mean_position_error_mm", "mean_orientation_error_deg")]
            published = ([f"{value:.4f}" for value in paper[label]] if label in paper
                         else ["— (not in the paper)"] * 2)
            lines.append(f"| {ROW_LABELS[label]} | {simulated[0]} | {published[0]} "
                         f"| {simulated[1]} | {published[1]} |")
        lines.append("")
    lines += ["### Section 5.1: k_d sweep (manual compensation from 6 mm along z)", "",
              "| k_d | mean position (mm) | final position (mm) | settles to 10 % at (s) "
              "| mean orientation (deg) |", "|---|---|---|---|---|"]
    for row in results["kd_sweep"]:
        settle = row["position_settling_time_s"]
        lines.append(f"| {row['k_d']:g} | {row['mean_position_error_mm']:.4f} "
                     f"| {row['final_position_error_mm']:.4f} "
                     f"| {'never' if settle is None else f'{settle:.2f}'} "
                     f"| {row['mean_orientation_error_deg']:.4f} |")
    meta = results["meta"]
    lines += ["", f"{meta['simulated_seconds']:.1f} s simulated in {meta['wall_seconds']:.1f} s "
              f"of wall time{' (quick)' if meta['quick'] else ''}."]
    lines += [f"Trial {name} failed: {error}" for name, error in meta.get("failed", {}).items()]
    lines += [f"Trial {name} did not finish." for name in meta.get("not_finished", [])]
    return "\n".join(lines + [""])
