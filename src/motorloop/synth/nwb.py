"""Write simulated sessions as NWB files in the Neural Latents Benchmark layout.

``/units`` (``spike_times``, ``obs_intervals``, ``heldout``), ``/intervals/trials`` with the task
columns, and ``/processing/behavior`` with ``hand_pos``, ``hand_vel``, ``cursor_pos`` (and ``emg``
for cycling) at 1 kHz, the layout of DANDI 000128/000129.
"""

from __future__ import annotations

import datetime as dt
import os
import random
import uuid
from pathlib import Path
from unittest import mock

import numpy as np
from pynwb import NWBHDF5IO, NWBFile, TimeSeries
from pynwb.file import Subject
from pynwb.misc import Units

from motorloop.synth.sessions import BEHAVIOR_RATE_HZ, SessionData

TRIAL_COLUMN_DESCRIPTIONS = {
    "target_on_time": "time the target(s) appeared (s)",
    "go_cue_time": "time of the GO cue (s)",
    "move_onset_time": "time of (first) movement onset (s)",
    "second_move_onset_time": "time of the second movement onset (s)",
    "trial_type": "condition index (target, configuration or speed)",
    "success": "whether the trial was successful",
    "split": "NLB data split",
    "target_pos": "target positions of the trial, one row per target (mm)",
    "reach_onset_times": "movement onset of every reach of the trial (s)",
}
SPIKE_RESOLUTION_S = 1 / 30000  # a 30 kHz acquisition system, as on Utah-array rigs
SESSION_START = dt.datetime(2020, 1, 1, tzinfo=dt.timezone.utc)


def write_session_nwb(session: SessionData, path: str | os.PathLike, seed: int) -> Path:
    """Write ``session`` to ``path`` (atomically: temporary file, then rename)."""
    path = Path(path)
    nwb = NWBFile(
        session_description=f"motorloop synthetic {session.task} session {session.name}",
        identifier=str(uuid.uuid5(uuid.NAMESPACE_URL, f"motorloop/{session.name}/{seed}")),
        session_start_time=SESSION_START,
        file_create_date=SESSION_START,
        experimenter=["Generator, Motorloop"],
        lab="motorloop",
        institution="motorloop",
        experiment_description="Synthetic spikes from rotational latent dynamics (known truth).",
        keywords=["motor cortex", "synthetic", session.task],
        subject=Subject(subject_id=session.subject, species="Macaca mulatta", sex="M",
                        age="P8Y", description="synthetic monkey"),
    )
    _add_trials(nwb, session)
    _add_units(nwb, session)
    _add_behavior(nwb, session)
    _seed_object_ids(nwb, seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.nwb")
    try:
        with NWBHDF5IO(tmp, "w") as io:
            io.write(nwb)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _seed_object_ids(nwb: NWBFile, seed: int) -> None:
    """Replace hdmf's random object IDs (uuid4) by seeded ones, so that the same config writes
    byte-identical files. hdmf draws them through ``hdmf.container.uuid4``."""
    rng = random.Random(seed)
    with mock.patch("hdmf.container.uuid4", lambda: uuid.UUID(int=rng.getrandbits(128), version=4)):
        nwb.generate_new_id()


def _add_trials(nwb: NWBFile, session: SessionData) -> None:
    trials = session.trials
    extra = [c for c in trials.columns if c not in ("start_time", "stop_time")]
    for column in extra:
        ragged = isinstance(trials[column].iloc[0], np.ndarray)
        nwb.add_trial_column(column, TRIAL_COLUMN_DESCRIPTIONS[column], index=ragged)
    for row in trials.itertuples(index=False):
        values = row._asdict()
        nwb.add_trial(**{k: (v.tolist() if isinstance(v, np.ndarray) else v)
                         for k, v in values.items()})


def _add_units(nwb: NWBFile, session: SessionData) -> None:
    end = float(session.trials["stop_time"].iloc[-1])
    nwb.units = Units(name="units", description="synthetic sorted units",
                      resolution=SPIKE_RESOLUTION_S)
    nwb.add_unit_column("heldout", "whether the unit is held out in NLB evaluation")
    for unit, times in enumerate(session.spike_times):
        times = np.round(times / SPIKE_RESOLUTION_S) * SPIKE_RESOLUTION_S
        nwb.add_unit(spike_times=times, obs_intervals=[[0.0, end]], heldout=False, id=unit)


def _add_behavior(nwb: NWBFile, session: SessionData) -> None:
    module = nwb.create_processing_module("behavior", "hand kinematics (and EMG) at 1 kHz")
    for name, data in session.behavior.items():
        module.add(TimeSeries(name=name, data=data, unit=session.behavior_units[name],
                              rate=BEHAVIOR_RATE_HZ, starting_time=0.0,
                              description=f"{name} sampled at {BEHAVIOR_RATE_HZ:g} Hz"))
